// The network of the paper as a constant model: derived structure (place-field grid, recurrent
// stencil, action-cell headings), the algebraic maps (rates, place input, heading code, action
// sigmoid), the state layout over one contiguous buffer, and the continuous right-hand side
//
//   tau_I dI_j/dt   = -I_j + lambda psi_j sum_k w^place_jk x_k D_k F_k + P_j(t) [- inh]   (eq. place cell dynamics)
//   x_j             = clip(alpha (I_j - epsilon), 0, rate_max)                             (eq. rate)
//   dD_k/dt         = (1 - D_k)/tau_STD - x_k D_k F_k                                       (eq. STD)
//   dF_k/dt         = (U - F_k)/tau_STF + U (1 - F_k) x_k                                   (eq. STF)
//   dpsi_j/dt       = (psi_ss - psi_j)/tau_psi + (psi_max - 1)/(1 + exp(-beta (x_j - x_psi))), psi <= psi_max
//                     (a projected flow: dpsi = 0 at the cap; I reads min(psi, psi_max), so an
//                     overshoot of the cap within one variable step's error is never used)
//   y~_i            = 1/(1 + exp(-c1 (sum_j w_ij x_j - c2)))                                (eq. sigmoid, midpoint form)
//   de_ij/dt        = -e_ij/tau_e + g_i x_j,   g_i = (y_i - y~_i) y~_i (1 - y~_i)           (eq. eligibility trace)
//   dw_ij/dt        = eta/sigma^2 R e_ij  [projected: w >= 0, |w_:j| = const]               (eq. learning rule)
//
// The model holds no mutable state: all that changes lives in the state buffer and in the
// caller's Drive and Workspace. Nothing here allocates after construction.
#pragma once

#include "common/cpu_dispatch.hpp"
#include <array>
#include <cstddef>
#include <vector>

#include "common/vmath.hpp"
#include "model/params.hpp"

namespace revreplay::model {

// Offsets of the named blocks in the state vector, for N place cells and A action cells (100 and
// 72 by default). Matrices (A x N) are column-major: the A synapses of place cell j are
// contiguous, so work on active place cells touches whole columns.
struct Layout {
  int I = 0;      // (N) A, place-cell activity
  int D = 0;      // (N) 1, short-term depression
  int F = 0;      // (N) 1, short-term facilitation
  int psi = 0;    // (N) 1, intrinsic plasticity
  int inh = -1;   // (1) A, global inhibition (only if enabled)
  int e = 0;      // (A x N) eligibility trace
  int W = 0;      // (A x N) place->action weights
  int size = 0;
  int head = 0;   // length of the place-cell block before e
};

// What the rule driving the eligibility is during a segment.
enum class Rule {
  explore,          // g = (y - y~) y~ (1 - y~), y supplied (heading code or held sample)
  replay_absolute,  // g = y_replay y~ (1 - y~)           (published: y - y~ = y_replay)
  replay_difference // g = (y_replay - y~) y~ (1 - y~)    (paper's supervised rule)
};

// Inputs of the right-hand side over one smooth segment, at one time t (filled by the caller).
struct Drive {
  const double* place_input = nullptr;  // (N) A, P(t) entering dI/dt (may be all zero)
  const double* y = nullptr;            // (A) action values for Rule::explore
  const double* tag = nullptr;          // (A x N) frozen tag T for the replay rules
  double lambda = 0;                    // recurrent gate
  double reward = 0;                    // R: dW/dt = eta/sigma^2 R e
  Rule rule = Rule::explore;
  bool frozen = false;                  // only W moves (published wall manoeuvre, e frozen)
  // Cells held at psi_max (dpsi = 0) by an event-located cap (CVODE); nullptr: the projected
  // flow's local rule (dpsi = 0 where psi >= psi_max and the drive is positive).
  const unsigned char* psi_capped = nullptr;
  // Weights clipped at 0 by an event (CVODE; A x N): held (dw = 0) until their push turns
  // positive; nullptr: the local rule (dw = 0 where w <= 0 and the push is negative).
  const unsigned char* w_clipped = nullptr;
};

// Which synapse columns (the A synapses of one place cell) a state vector holds, and where.
// The full layout holds all N in cell order (e at Layout::e, W at Layout::W). An active-set
// state (CVODE) holds only a few "slots": the columns of cells that fire or may fire; the other
// columns evolve in closed form outside the state (sim/active_set_engine.cpp).
//
// Without recurrent input (lambda = 0) a silent cell's D, F and psi do not affect anything either,
// so the place-cell block can be compact too: I of all N cells, the inhibition, then D, F and
// psi of the slotted cells only (`D >= 0`). With lambda != 0 the block is the full one.
struct ColumnMap {
  int n = 0;                        // slots
  const int* cell = nullptr;        // slot -> place cell (nullptr: identity)
  const int* slot = nullptr;        // place cell -> slot, or -1 (nullptr: identity)
  int e = -1;                       // offset of the e slots (A values each) in the state
  int W = -1;                       // offset of the W slots, or -1: W is not in the state
  const double* W_const = nullptr;  // column-major A x N: the weights of cells without a W slot
  // Compact place-cell block (lambda = 0 only): offsets of the slots' D, F, psi (n each) and of
  // the inhibition (-1: none); D = -1: the full block of Layout.
  int D = -1, F = -1, psi = -1, inh = -1;
  int cell_of(int s) const { return cell ? cell[s] : s; }
  int slot_of(int j) const { return slot ? slot[j] : j; }
};

// Scratch space for one right-hand-side evaluation (one per integrator; not shared), sized at
// construction (Network::workspace()): nothing is allocated in a right-hand side.
struct Workspace {
  Workspace() = default;
  Workspace(int n_place, int n_action)
      : x(std::size_t(n_place)), xdf(std::size_t(n_place)), syn(std::size_t(n_place)),
        ytilde(std::size_t(n_action)), yrep(std::size_t(n_action)), g(std::size_t(n_action)),
        acc(std::size_t(n_action)), active(std::size_t(n_place)), wcol(std::size_t(n_place)) {}
  std::vector<double> x;       // Hz, rates
  std::vector<double> xdf;     // x D F
  std::vector<double> syn;     // recurrent input
  std::vector<double> ytilde;  // y~
  std::vector<double> yrep;    // y_replay
  std::vector<double> g;       // postsynaptic factor of the eligibility
  std::vector<double> acc;     // scratch of the action sums (size-generic kernels)
  std::vector<int> active;     // indices of place cells with x > 0
  std::vector<const double*> wcol;  // their weight columns
  int n_active = 0;
};

class Network {
 public:
  explicit Network(const Params& p);

  const Params& params() const { return p_; }
  const Layout& layout() const { return L_; }
  int size() const { return L_.size; }
  // The size: N = n_grid()^2 place cells, A action cells, N A synapses.
  int n_grid() const { return ng_; }
  int n_place() const { return np_; }
  int n_action() const { return na_; }
  int n_syn() const { return np_ * na_; }
  // A workspace of this network's size.
  Workspace workspace() const { return Workspace(np_, na_); }
  // Effective grid spacing and field width (m): the parameters times model::geometry_scale.
  double spacing() const { return spacing_; }
  double field_width() const { return width_; }

  // Place-field centre of cell k (k = row*n + col, row 0 north, col 0 west; the centres are
  // (c - (n-1)/2) spacing(): +-0.9 m by default).
  double centre_x(int k) const { return cx_[std::size_t(k % ng_)]; }
  double centre_y(int k) const { return cy_[std::size_t(k / ng_)]; }
  // The cell whose field centre is nearest to (x, y); a tie goes to the eastern / southern cell.
  int nearest_cell(double x, double y) const;
  // Heading coded by action cell i (rad), 360/A degrees apart (5 by default).
  double action_angle(int i) const { return angle_[std::size_t(i)]; }
  // Recurrent stencil: neighbours of cell j and the weights w^place_jk.
  int n_neighbours(int j) const { return nn_[std::size_t(j)]; }
  int neighbour(int j, int m) const { return nb_[std::size_t(j)][std::size_t(m)]; }
  double neighbour_weight(int j, int m) const { return nw_[std::size_t(j)][std::size_t(m)]; }

  // I^place_j = I_max exp(-|p - c_j|^2 / (2 d^2)), separable: 2n exps for n^2 cells. (A)
  void place_input(double px, double py, double* out) const;
  // Heading code y_i = exp(-wrap(theta - theta_i)^2 / w), w = theta_d^2 or 2 theta_d^2; also
  // the random-walk code when centred on theta_random_walk (paper eq. random walk, y_max = 1).
  void heading_code(double theta, double* out) const;
  void rate(const double* I, double* x) const;  // clip(alpha (I - eps), 0, rate_max)
  double sigmoid_arg(double wx) const;          // argument of the action sigmoid for sum w x
  // Right-hand side of dpsi/dt for one cell (eq. intrinsic plasticity), without the cap.
  double psi_drive(double psi, double x) const {
    return (p_.psi_ss - psi) / p_.tau_psi + (p_.psi_max - 1.0) * logistic(p_.psi_beta * (x - p_.psi_x_half));
  }
  static double logistic(double a) { return common::vlogistic(a); }  // 1/(1 + exp(-a))

  // Indices of the cells with x > 0 into ws.active; returns the count.
  int collect_active(const double* x, Workspace& ws) const;
  // y~ = sigmoid(c1 (W x - c2)) using only active columns; W is column-major A x N.
  // With weight_norm = l2_clip negative weights (integration round-off) are read as 0.
  void action_mean(const double* W, const double* x, Workspace& ws, double* ytilde) const;
  // y_replay = sigmoid(c1 ((W + T) x - c2)).
  void action_replay(const double* W, const double* T, const double* x, Workspace& ws,
                     double* yrep) const;
  // The same with the active cells' weight columns already in ws.wcol.
  REVREPLAY_HOT void action_mean_cols(const double* x, Workspace& ws, double* ytilde) const;
  REVREPLAY_HOT void action_replay_cols(const double* T, const double* x, Workspace& ws, double* yrep) const;
  // Population vector (angle, magnitude) of the A action values (paper eqs. theta_target, m).
  void population_vector(const double* y, double& angle, double& magnitude) const;

  // Initial state: I = 0, D = 1, F = U, psi = psi_ss, e = 0, W as given (column-major).
  void initial_state(double* state, const double* W0) const;
  // psi <= psi_max and D, F in [0, 1] (the projection at restarts and after Euler steps).
  void clamp_bounds(double* state) const;
  // Weight normalisation of the preset: l2_clip (clip < 0, each column / its L2 norm) or
  // l1_initial (each column / its sum). Columns that are all zero are left at zero.
  void normalise_weights(double* W, bool initial) const;

  // The continuous right-hand side: writes d(state)/dt into `out`. Allocation-free.
  // With `frozen_W` the state is only the prefix before W (layout().W values: dW/dt = 0 in
  // phases without reward) and W is read from frozen_W; `out` then has layout().W values.
  void rhs(const double* state, double* out, const Drive& drive, Workspace& ws,
           const double* frozen_W = nullptr) const;
  // The same over a state that holds the synapse columns `cols` (the place-cell block first,
  // layout().head values). A cell that fires without a slot contributes to y~ through
  // cols.W_const; its own eligibility is not represented (the caller keeps such cells slotted).
  void rhs(const double* state, double* out, const Drive& drive, Workspace& ws, const ColumnMap& cols) const;
  // The full layout as a ColumnMap (all N columns; W in the state unless frozen_W is given).
  ColumnMap full_columns(const double* frozen_W = nullptr) const;

  // Diagonal of the Jacobian (for the Jacobi preconditioner), approximated per block.
  void jacobian_diagonal(const double* state, const Drive& drive, Workspace& ws, double* diag) const;
  void jacobian_diagonal(const double* state, const Drive& drive, Workspace& ws, const ColumnMap& cols,
                         double* diag) const;

 private:
  Params p_;
  int ng_, np_, na_;  // grid side, place cells, action cells
  Layout L_;
  double spacing_ = 0, width_ = 0;  // effective grid spacing and field width (m)
  std::vector<double> cx_, cy_;
  std::vector<double> angle_, cos_, sin_;
  std::vector<int> nn_;
  std::vector<std::array<int, 8>> nb_;
  std::vector<std::array<double, 8>> nw_;
  double code_den_ = 0;  // theta_d^2 or 2 theta_d^2 (rad^2)

  // Stages of rhs().
  REVREPLAY_HOT void place_cells_rhs(const double* s, double* out, const Drive& dr, Workspace& ws) const;
  REVREPLAY_HOT void compact_place_rhs(const double* s, double* out, const Drive& dr, Workspace& ws, const ColumnMap& cols) const;
  void action_factor(const double* s, const Drive& dr, Workspace& ws, const ColumnMap& cols) const;
  REVREPLAY_HOT void eligibility_rhs(const double* s, double* out, Workspace& ws, const ColumnMap& cols) const;
  REVREPLAY_HOT void weights_rhs(const double* s, double* out, const Drive& dr, const ColumnMap& cols) const;
};

}  // namespace revreplay::model
