// The published implementation's 10 ms stepper (docs/model.md §N3), step for step and in
// the same order. Iteration n reads the pose and reward of row n and computes every new value
// from the values of iteration n-1:
//
// exploration (R = 0)
//   1 I = I' + dt/tau_I (-I' + Ip')           (lambda = 0; the place input lags one step)
//   2 x = clip(alpha (I - eps), 0, 100)
//   3 psi = min(psi' + dt((psi_ss - psi')/tau_psi + (psi_max - 1) sig(beta (x' - x_psi))), psi_max)
//   4 D = D' + dt((1 - D')/tau_D - x'D'F'),  F = F' + dt((U - F')/tau_F + U(1 - F')x')
//   5 Ip = I_max exp(-|p_n - c|^2 / 2d^2); the replay path records the cell nearest to p_n
//   6 y~ = sig(c1 (W'x' - c2))
//   7 y = heading code of theta_n
//   8 e = e' + dt(-e'/tau_e + (y' - y~') y~' (1 - y~') (x) x')
// reward period (R = +1; t_r = 0.01, 0.02, ... accumulated by addition)
//   first iteration: tag T = 0.1 sgn(e'); the replay mechanism's plan from the recorded path
//   I = I' + dt/tau_I (-I' + psi' sum w x'D'F' + P), P = the plan's injection while
//     start < t_r < end of the plan (reverse: Ip' while 1 < t_r < 1.1), the k-th iteration of
//     that window taking the segment under start + (k + 1/2) dt
//   x, psi, D, F as 2-4;  W = normalise(W' + dt eta/sigma^2 R e');  e as 8
//   y~ = sig(c1(W'x' - c2)),  y = y~ + sig(c1((W' + T)x' - c2))
//   t_r > 2: psi <- psi_ss, e <- 0, the period ends
// wall (first row of a run of R = -1 rows)
//   n_wall = round(wall_duration/dt) updates W = normalise(W + dt eta/sigma^2 (-1) e'), e' frozen;
//   then e <- 0, psi <- psi_ss; the network is frozen for the rest of the run.
//
// Other presets' switches are honoured where they have a meaning in this scheme (sigmoid form,
// heading width, replay target, goal rule, weight normalisation, recurrent gating).
//
// Cost: the eligibility is stored as scale * E so that its decay is one scalar multiply per step;
// only columns of active place cells (x > 0) enter W x, the outer product and the tag; the
// weight update and normalisation touch only columns whose trace is non-zero.
#pragma once

#include <array>
#include <vector>

#include "common/cpu_dispatch.hpp"
#include "model/network.hpp"
#include "model/replay/mechanism.hpp"

namespace revreplay::integrate {

struct StepEvents {
  bool reward_on = false;        // first iteration of a reward period
  bool injection_start = false;  // first iteration with the replay input (its first segment)
  bool injection_end = false;    // first iteration after the replay input (its last segment)
  bool reset = false;            // end of a reward period (psi, e reset)
  bool wall = false;             // wall updates applied
};

class PublishedStepper {
 public:
  // W0: initial weights, column-major 72 x 100, used as given.
  PublishedStepper(const model::Network& net, const double* W0);

  // One iteration. `sample_y` (72) replaces the heading code as y when exploration_y = sample
  // (the caller's held decision sample); pass nullptr otherwise.
  StepEvents step(double px, double py, double theta, int reward, const double* sample_y = nullptr);

  // Between trials of the closed loop (per trial.reset): psi and e, or everything but W.
  void reset_trial();
  // The published end of a reward period / timeout: psi <- psi_ss, e <- 0 (and the replay path
  // starts afresh: psi was its memory).
  void reset_psi_elig();
  bool in_reward() const { return in_reward_; }
  // The replay mechanism's random stream (needed by replay.mechanism = shuffled); not owned.
  void set_replay_draws(model::replay::Draws* draws) { draws_ = draws; }
  // The cells visited since the last psi/eligibility reset, and the plan of the last reward onset.
  const model::replay::Path& replay_path() const { return path_; }
  const model::replay::Plan& replay_plan() const { return plan_; }
  bool frozen() const { return frozen_; }
  void unfreeze() { frozen_ = false; }  // closed loop: the wall manoeuvre is over

  // Current values (after the last iteration).
  const double* I() const { return I_.data(); }
  const double* x() const { return x_.data(); }
  const double* psi() const { return psi_.data(); }
  const double* D() const { return D_.data(); }
  const double* F() const { return F_.data(); }
  const double* place_input() const { return Ip_.data(); }
  const double* ytilde() const { return yt_.data(); }
  const double* y() const { return y_.data(); }
  const double* W() const { return W_.data(); }
  void eligibility(double* out) const;  // e = scale * E, column-major 72 x 100
  // Throws NumericalError naming the first non-finite value (after `trial`, for the message).
  void check_finite(int trial) const;

 private:
  // (step's body; its own name so that it can be compiled per CPU, common/cpu_dispatch.hpp)
  REVREPLAY_HOT StepEvents step_impl(double px, double py, double theta, int reward, const double* sample_y);
  REVREPLAY_HOT void update_column(int j, double cs);
  void wall_updates();
  REVREPLAY_HOT void decay_and_accumulate(const double* g, const double* xp, double dt);
  void plan_replay();
  const double* injection(StepEvents& ev);

  const model::Network& net_;
  const model::Params& p_;
  std::array<double, model::kPlace> I_{}, x_{}, psi_{}, D_{}, F_{}, Ip_{};
  std::array<double, model::kAction> yt_{}, y_{};
  std::vector<double> W_, E_, T_;
  model::Workspace ws_;  // active columns of x'
  std::array<bool, model::kPlace> touched_{};  // columns whose trace may be non-zero
  std::array<int, model::kPlace> touched_list_{};
  int n_touched_ = 0;
  double scale_ = 1.0;   // e = scale_ * E_
  bool in_reward_ = false;
  double t_r_ = 0;
  // Replay: the mechanism, its plan for this reward period, the segment being injected, the
  // iterations of the injection window so far.
  const model::replay::Mechanism& mech_;
  const bool replay_on_;
  model::replay::Draws* draws_ = nullptr;
  model::replay::Path path_;
  model::replay::Plan plan_;
  int seg_ = 0;
  long window_k_ = 0;
  int input_seg_ = -1;  // the segment whose place input cell_input_ holds
  std::array<double, model::kPlace> cell_input_{};
  bool injecting_ = false;
  bool frozen_ = false;
  int prev_reward_ = 0;
};

}  // namespace revreplay::integrate
