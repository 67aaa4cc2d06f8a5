// How to advance a model: the system interface the integrators see, and the integrators. The
// integrators know no model (integrate stands on common only); the registered ones are listed in
// integrate/registry.hpp (numerics.integrator).
//
// A System is a right-hand side over one contiguous state (plus optional root functions, a
// Jacobian diagonal and a projection onto the state's bounds). The caller owns everything that
// is piecewise constant (the "drive"): after changing it, the caller calls reset() so that no
// step spans a discontinuity.
#pragma once

#include <memory>
#include <string>
#include <vector>

namespace revreplay::integrate {

enum class Method { adams, bdf };     // CVODE: Adams + fixed point, or BDF + matrix-free SPGMR
enum class Precond { none, jacobi };  // BDF/SPGMR preconditioner

class System {
 public:
  virtual ~System() = default;
  virtual int size() const = 0;
  // The largest size() the system will ever have (an active set grows and shrinks between
  // restarts; the integrator allocates this much once).
  virtual int capacity() const { return size(); }
  // dy/dt at (t, y). May throw; the integrator stops and rethrows.
  virtual void rhs(double t, const double* y, double* ydot) = 0;
  // Event witnesses g_k(t, y); a root is a sign change in the direction given by root_directions.
  virtual int n_roots() const { return 0; }
  virtual void roots(double /*t*/, const double* /*y*/, double* /*g*/) {}
  virtual std::vector<int> root_directions() const { return {}; }  // +1 rising, -1 falling, 0 both
  // Diagonal of df/dy (Jacobi preconditioner).
  virtual void jacobian_diagonal(double /*t*/, const double* /*y*/, double* /*diag*/) {}
  // Projection onto the state's bounds, applied by a fixed-step integrator after every step
  // (Euler); a variable-step one keeps the bounds by events instead.
  virtual void project(double* /*y*/) {}
  // A human-readable name of state component i, for failure messages ("W[12,40]").
  virtual std::string component_name(int i) const { return "y[" + std::to_string(i) + "]"; }
};

struct Stats {
  long steps = 0;
  long rhs_evals = 0;
  long error_test_failures = 0;
  long nonlinear_iterations = 0;
  long nonlinear_failures = 0;
  long linear_iterations = 0;
  long preconditioner_setups = 0;
  long root_evals = 0;
  long resets = 0;
  // Filled by the network engine (CVODE's active set): why it restarted, and how large the
  // integrated state was on average (state_seconds / seconds).
  long entries = 0;      // columns slotted by an entry witness
  long psi_events = 0;   // psi cap and release events
  long clip_events = 0;  // weight clip and release events on integrated columns
  long closed_form_clips = 0;  // clips solved in closed form (silent columns, the wall flow)
  double state_seconds = 0, seconds = 0;
  Stats& operator+=(const Stats& o);
};

enum class Advance { reached, root };

class Integrator {
 public:
  virtual ~Integrator() = default;
  // Start (or restart after a discontinuity) at (t0, y0); y0 has the system's current size().
  virtual void reset(double t0, const double* y0) = 0;
  // Integrate towards tout without stepping past tstop (tstop >= tout). On return t() is tout,
  // or the time of the first root if one comes first (Advance::root, see roots_found()).
  virtual Advance advance(double tout, double tstop) = 0;
  virtual double t() const = 0;
  // State at t() (dense output for CVODE, linear interpolation on the grid for Euler).
  virtual const double* y() const = 0;
  // Which roots fired at the last Advance::root (1 / -1 direction, 0 none), size n_roots().
  virtual const std::vector<int>& roots_found() const = 0;
  virtual Stats stats() const = 0;
  virtual std::string name() const = 0;
};

struct Options {
  Method method = Method::adams;
  Precond precond = Precond::none;
  double rtol = 1e-6;
  double atol = 1e-8;
  double max_step = 0;   // 0: unlimited
  long max_steps = 1000000;
  int max_order = 0;     // 0: CVODE's default
  double dt = 0.01;      // Euler
};

}  // namespace revreplay::integrate
