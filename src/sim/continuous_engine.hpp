// The network in continuous time, driven by a pose source and the task protocol
// (sim/protocol.hpp: the phases, their drives and switch times): the part the two continuous
// engines share (sim/engine.hpp). ActiveSetEngine (sim/active_set_engine.cpp, CVODE) and
// FullStateEngine (sim/full_state_engine.cpp, plain Euler) add the integrated system. This is the hybrid layer's view of the network: it turns the protocol's phase drive into
// the right-hand side's piecewise-constant drive (the tag, the injected place input, the held
// action values), integrates exactly up to each of the protocol's switches, re-initialises the
// integrator after every switch, and does the numerical part of each transition (the tag at the
// onset, the published wall flow, the psi/eligibility resets).
//
// The phases as the continuous model sees them (the protocol's phase table, in this model's terms):
//   explore       R = 0, lambda = 0, P(t) = place input of the pose, y per learn.exploration_y
//   goal          R = +1 for reward.goal_duration from the onset t_on; lambda per the table;
//                 P = the replay plan's segment (the place input of the onset pose, reverse, or of
//                 a visited cell's field centre) while one is on, else 0; every segment edge is a
//                 switch; tag T = tag sgn(e(t_on)); at the end psi <- psi_ss, e <- 0 ("reset")
//   wall_running  (wall.network = running) every variable runs with R = -1 for wall_duration
//   hold          (wall.network = frozen) the network is frozen; entered after the published
//                 wall procedure: W flows for wall_duration with e frozen (virtual time, the loop
//                 is frozen), then e <- 0 and psi <- psi_ss
// The replay path: in explore and wall_running (the phases whose place input is the pose) the
// engine records the cell nearest to the pose every kPathDt of the clock (the same grid for
// CVODE and Euler) and at the reward onset, into the protocol's path.
// A stop flag (set_stop, common/stop.hpp) is polled in every right-hand side: one long
// integration (a trace row gap of days) is interruptible; advance() then throws Stopped.
// Bounds: l2_clip weights live on {w >= 0, |w_:j| = 1}: W is projected onto that set when a
// weight-moving phase begins (the published first update normalises), and the flow keeps it
// there to integration accuracy. psi <= psi_max and D, F in [0, 1] hold for the flow itself;
// Euler projects after each step.
//
// Only what moves is integrated (CVODE). A synapse column whose place cell is silent evolves in
// closed form: its eligibility decays as exp(-t/tau_e) and its weights follow the great-circle
// solution of the projected flow (model/weight_flow.hpp); nothing else reads it. CVODE
// integrates the place-cell block and the "slotted" columns - cells that fire or are close to
// firing - and each silent cell has an entry witness (I_j reaching epsilon - margin) that slots
// its column, brought up to date, before it can fire. The closed-form columns are brought up to
// date lazily: when slotted, at a change of the drive, and when observed. The published wall
// flow (e frozen) is solved in closed form for every column. Plain Euler integrates the full
// state (FullStateEngine).
#pragma once

#include <array>
#include <atomic>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "common/buffer.hpp"
#include "integrate/integrator.hpp"
#include "model/network.hpp"
#include "model/replay/mechanism.hpp"
#include "sim/engine.hpp"
#include "sim/pose_source.hpp"
#include "sim/protocol.hpp"

namespace revreplay::sim {

class ContinuousEngine : public Engine {
 public:
  ~ContinuousEngine() override;

  void start(double t0);
  double t() const { return t_; }
  // Next time the engine itself switches the drive (injection, end of reward or wall), or inf.
  double next_internal_time() const { return proto_.next_switch(t_); }

  enum class Stop { reached, internal };
  // Integrate towards `target`, never stepping past `horizon` (the caller's next discontinuity:
  // end of the known pose, a decision, a trajectory row that changes the reward). Stops early at
  // an internal switch (processed before returning). Throws Stopped when the stop flag is set.
  Stop advance(double target, double horizon);

  // Mode changes at the current time (each re-initialises the integrator).
  void begin_reward() override;
  void begin_wall() override;
  void end_hold() override;
  void reset(const char* why) override;
  void trial_reset() override;
  void set_held_y(const double* y) override;  // learn.exploration_y = sample: the decision's action values
  void pose_jumped();                          // the pose source jumped (a new start): restart the integrator
  static constexpr double kPathDt = 0.01;      // s between the path's pose samples
  // Polled in every right-hand side and path sample (not owned; may be null).
  void set_stop(const std::atomic<bool>* stop) { stop_ = stop; }

  // Observables at t(), computed from the state (e and W: call sync() first or use weights()).
  const Observation& observe() override;
  // Brings every closed-form column up to t(): afterwards state(), e and W are all current.
  virtual void sync() {}
  const double* state() const { return y_.data(); }
  const double* weights() override;      // synced
  const double* eligibility() override;  // synced
  const double* ytilde() override;       // noise-free action means at t() (for decisions)
  const double* rates() override;        // place-cell rates at t()
  std::string integrator_name() const override { return integ_->name(); }
  // Throws NumericalError naming the first non-finite component (full state, synced).
  void check_finite(const char* where);

 protected:
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  ContinuousEngine(const model::Network& net, const double* W0, const PoseSource& poses);

  // ---- what each engine's integrated system adds
  virtual void restart() = 0;           // reset the integrator at (t_, y_)
  virtual void scatter(const double* y) = 0;  // integrator state -> y_
  virtual void process_roots() {}       // a root return of the integrator (witnesses)
  virtual void columns_current() {}     // everything held in closed form is current as of t_
  virtual void start_clock() {}         // start(): the engine's own bookkeeping begins at t_
  virtual void sync_place() {}          // closed-form place-cell values up to t_ (observe)
  virtual void wall_flow() = 0;         // the published wall procedure's weight flow, e frozen
  virtual const unsigned char* psi_capped() const { return nullptr; }

  bool moving() const { return drive_.reward != 0.0 && !drive_.frozen; }
  model::Drive drive_at(double t);  // the segment's drive with the pose-dependent inputs at t
  std::string component_name(int i) const;  // of the full layout
  void project(double* y) const;            // bounds (and the unit columns while W moves)
  void project_weights_unit();
  bool pose_input() const { return proto_.drive().input == Input::pose; }

  const model::Network& net_;
  const model::Params& p_;
  const int np_, na_, nsyn_;  // the network's size: place cells, action cells, synapses
  const PoseSource& poses_;
  const std::atomic<bool>* stop_ = nullptr;
  integrate::Integrator* integ_ = nullptr;
  std::vector<double> y_;  // the full state (closed-form columns as of their own times)
  double t_ = 0;
  // Drive of the current segment (from the protocol's PhaseDrive, apply_drive()).
  model::Drive drive_;
  std::vector<double> tag_;  // (A x N)
  common::Buffer<double> x_obs_;  // scratch: rates
  common::Buffer<double> v_buf_;  // scratch: one column's push
  model::Workspace ws_;

 private:
  void apply_drive();  // drive_ from the protocol's phase drive
  void process_internal();
  void record_path();             // the pose samples up to t_
  void restart_path();            // an empty path, sampled from t_ on
  const double* segment_input();  // the place input of the protocol's current segment

  common::Buffer<double> injection_;  // place input of the onset pose
  common::Buffer<double> cell_input_;  // place input of a segment's field centre
  common::Buffer<double> zeros_;
  common::Buffer<double> held_y_;
  long path_k_ = 0;  // next pose sample of the replay path: path_k_ * kPathDt
  common::Buffer<double> last_place_;  // last exploration place input (records)
  // Scratch (no allocation in rhs).
  common::Buffer<double> place_buf_;
  common::Buffer<double> y_buf_;
  common::Buffer<double> y_obs_, yt_obs_;
  common::Buffer<double> psi_obs_;
  Observation obs_;
};

// The integrator's options from the parameters (numerics.*).
integrate::Options solver_options(const model::Params& p);

// The continuous engine numerics.integrator's registry entry names (integrate/registry.hpp:
// Scope::active_set -> ActiveSetEngine, Scope::full_state -> FullStateEngine).
std::unique_ptr<ContinuousEngine> make_continuous_engine(const model::Network& net, const double* W0, const PoseSource& poses);
std::unique_ptr<ContinuousEngine> make_active_set_engine(const model::Network& net, const double* W0, const PoseSource& poses);
std::unique_ptr<ContinuousEngine> make_full_state_engine(const model::Network& net, const double* W0, const PoseSource& poses);

}  // namespace revreplay::sim
