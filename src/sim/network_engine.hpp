// The network in continuous time, driven by a pose source and the task protocol
// (sim/protocol.hpp: the phases, their drives and switch times), and advanced by CVODE or plain
// Euler. This is the hybrid layer's view of the network: it turns the protocol's phase drive into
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
// state as before.
#pragma once

#include "common/cpu_dispatch.hpp"
#include <array>
#include <memory>
#include <string>
#include <vector>

#include "integrate/integrator.hpp"
#include "model/network.hpp"
#include "model/replay/mechanism.hpp"
#include "sim/pose_source.hpp"
#include "sim/protocol.hpp"

namespace revreplay::sim {

struct Observation {
  double t = 0;
  const double* I = nullptr;            // (100) A
  const double* x = nullptr;            // (100) Hz
  const double* psi = nullptr;          // (100)
  const double* D = nullptr;            // (100)
  const double* F = nullptr;            // (100)
  const double* place_input = nullptr;  // (100) A, last exploration value during the reward
  const double* ytilde = nullptr;       // (72)
  const double* y = nullptr;            // (72) the y of the eligibility (y - y~ = target at the goal)
};

class NetworkEngine {
 public:
  NetworkEngine(const model::Network& net, const double* W0, const PoseSource& poses);
  ~NetworkEngine();
  NetworkEngine(const NetworkEngine&) = delete;
  NetworkEngine& operator=(const NetworkEngine&) = delete;

  void start(double t0);
  double t() const { return t_; }
  Phase phase() const { return proto_.phase(); }
  const Protocol& protocol() const { return proto_; }
  // Next time the engine itself switches the drive (injection, end of reward or wall), or inf.
  double next_internal_time() const;

  enum class Stop { reached, internal };
  // Integrate towards `target`, never stepping past `horizon` (the caller's next discontinuity:
  // end of the known pose, a decision, a trajectory row that changes the reward). Stops early at
  // an internal switch (processed before returning).
  Stop advance(double target, double horizon);

  // Mode changes at the current time (each re-initialises the integrator).
  void begin_reward();
  void begin_wall();
  void end_hold();
  // The transitions a reward signal asks for (Protocol::on_signal; a trajectory's reward column).
  void apply_signal(int reward);
  void reset_psi_elig(const char* why);
  void trial_reset();
  void set_held_y(const double* y);  // learn.exploration_y = sample: the decision's action values
  void pose_jumped();                 // the pose source jumped (a new start): restart the integrator
  // The replay mechanism's random stream (needed by replay.mechanism = shuffled); not owned.
  void set_replay_draws(model::replay::Draws* draws) { proto_.set_replay_draws(draws); }
  // The cells visited since the last psi/eligibility reset, and the plan of the last reward onset.
  const model::replay::Path& replay_path() const { return proto_.path(); }
  const model::replay::Plan& replay_plan() const { return proto_.plan(); }
  static constexpr double kPathDt = 0.01;  // s between the path's pose samples

  // Observables at t(), computed from the state (e and W: call sync() first or use weights()).
  const Observation& observe();
  // Brings every closed-form column up to t(): afterwards state(), e and W are all current.
  void sync();
  const double* state() const { return y_.data(); }
  const double* weights();      // synced
  const double* eligibility();  // synced
  // Noise-free action means at t() (for decisions).
  const double* ytilde_now();
  std::vector<EngineEvent>& events() { return proto_.events(); }
  integrate::Stats stats() const;
  std::string integrator_name() const { return integ_->name(); }
  // Throws NumericalError naming the first non-finite component (full state, synced).
  void check_finite(const char* where);

 private:
  class FullSystem;
  class PrefixSystem;
  class ActiveSystem;
  friend class FullSystem;
  friend class PrefixSystem;
  friend class ActiveSystem;

  // ---- the integrated system
  void restart();             // reset the integrator at (t_, y_)
  void scatter(const double* y);  // integrator state -> y_
  bool moving() const { return drive_.reward != 0.0 && !drive_.frozen; }
  model::Drive drive_at(double t);  // the segment's drive with the pose-dependent inputs at t
  void rhs_full(double t, const double* y, double* ydot);
  void rhs_prefix(double t, const double* y, double* ydot);
  void rhs_active(double t, const double* y, double* ydot);
  void roots(double t, const double* y, double* g);  // CVODE: psi caps, entries, clips
  void member_witnesses(const double* y, double* g) const;  // per cell / column (3 x 100)
  REVREPLAY_HOT double column_witness(const double* y, int slot) const;
  double psi_witness(const double* y, int cell) const;
  int n_roots() const { return use_caps_ ? 4 : 0; }
  std::string component_name(int i) const;          // of the full layout
  std::string active_component_name(int i) const;   // of the active-set layout
  bool process_roots();  // caps, clips, entries that fired at the last root return; restarts

  // ---- the active set (CVODE)
  void choose_slots();          // at a restart: which columns CVODE integrates
  void advance_lazy(int j);     // closed-form column j up to t_
  void advance_place_lazy(int j);  // closed-form D, F, psi of silent cell j up to t_ (compact block)
  void sync_place();
  double psi_of(const double* y, int k, bool& present) const;  // psi of cell k in the integrated state
  void pack(double* out) const; // y_ -> active-set state

  // ---- protocol
  void apply_drive();  // drive_ from the protocol's phase drive
  bool pose_input() const { return proto_.drive().input == Input::pose; }
  void project_weights_unit();
  void project(double* y) const;
  static void project_tramp(void* ctx, double* y) { static_cast<NetworkEngine*>(ctx)->project(y); }
  void process_internal();
  void record_path();             // the pose samples up to t_
  void restart_path();            // an empty path, sampled from t_ on
  const double* segment_input();  // the place input of the protocol's current segment
  void wall_flow_closed_form();
  void wall_flow_euler();
  void update_caps();       // which cells sit at psi_max with a positive drive; which weights sit at 0
  double weight_push(int n) const;  // k e_n: the unprojected push on weight n (full layout)

  const model::Network& net_;
  const model::Params& p_;
  const PoseSource& poses_;
  const bool cvode_;
  // psi <= psi_max under CVODE: each cell's cap is an event (psi reaches psi_max while rising:
  // hold it there; its drive turns negative: release), so no step passes the cap.
  bool use_caps_ = false;
  std::array<unsigned char, model::kPlace> capped_{};
  // w >= 0 under CVODE (l2_clip, weight-moving phases): a weight reaching 0 under a negative
  // push is held at exactly 0 (an event: the smallest free weight reaches 0), and released by
  // the right-hand side when its push turns positive.
  bool use_clips_ = false;
  std::vector<unsigned char> clipped_;

  // Euler: two integrators over one state: the full system while the weights move (R != 0),
  // and the prefix before W otherwise (dW/dt = 0 exactly; W is then a constant input).
  // CVODE: one integrator over the active set, whose length changes at restarts.
  std::unique_ptr<FullSystem> full_sys_;
  std::unique_ptr<PrefixSystem> prefix_sys_;
  std::unique_ptr<ActiveSystem> active_sys_;
  std::unique_ptr<integrate::Integrator> full_, part_, active_;
  integrate::Integrator* integ_ = nullptr;
  std::vector<double> y_;  // the full state (closed-form columns as of lazy_t_)
  double t_ = 0;
  Protocol proto_;

  // Active set (CVODE).
  int n_slots_ = 0;
  std::array<int, model::kPlace> slot_cell_{};  // slot -> cell, ascending
  std::array<int, model::kPlace> slot_of_{};    // cell -> slot or -1
  std::array<double, model::kPlace> lazy_t_{};  // time of an unslotted column's stored e, W
  // Without recurrent input the place-cell block is compact too (model::ColumnMap): silent
  // cells' D, F, psi relax in closed form from place_t_ (their x = 0 fixed point).
  bool place_compact_ = false, compact_ok_ = false;
  std::array<double, model::kPlace> place_t_{};
  double psi_silent_ = 0;  // psi's fixed point at x = 0
  std::array<unsigned char, model::kPlace> enter_{};  // entry witnesses that fired
  model::ColumnMap cols_;
  std::vector<double> packed_;
  double I_entry_ = 0, I_drop_ = 0;  // entry and exit thresholds of a column (A)
  bool can_fire_ = true;              // alpha > 0
  integrate::Stats astats_;  // the active-set counters
  double last_size_t_ = 0;

  // Drive of the current segment (from the protocol's PhaseDrive, apply_drive()).
  model::Drive drive_;
  std::vector<double> tag_;                      // (72 x 100)
  std::array<double, model::kPlace> injection_{};  // place input of the onset pose
  std::array<double, model::kPlace> cell_input_{};  // place input of a segment's field centre
  std::array<double, model::kPlace> zeros_{};
  std::array<double, model::kAction> held_y_{};
  long path_k_ = 0;  // next pose sample of the replay path: path_k_ * kPathDt
  std::array<double, model::kPlace> last_place_{};  // last exploration place input (records)

  // Scratch (no allocation in rhs).
  model::Workspace ws_;
  std::vector<double> diag_scratch_;
  std::array<double, model::kPlace> place_buf_{};
  std::array<double, model::kAction> y_buf_{};
  std::array<double, model::kAction> y_obs_{}, yt_obs_{};
  std::array<double, model::kPlace> x_obs_{}, psi_obs_{};
  std::array<double, model::kAction> v_buf_{};
  std::array<double, 3 * model::kPlace> members_{};
  Observation obs_;
};

}  // namespace revreplay::sim
