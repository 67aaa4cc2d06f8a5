// The published implementation's 10 ms stepping scheme (docs/model.md §N3), step for step and
// in the same order. It knows no rewards, walls or replay: each iteration is given its drive
// (StepDrive) by the protocol (sim/protocol.hpp, run by sim/published_engine.hpp); it is the model's discrete form (not a
// solver over a System), so it lives in model/ beside the continuous right-hand side. Iteration n
// reads the drive of row n and computes every new value from the values of iteration n-1:
//
// pose-driven iteration (exploration)
//   1 I = I' + dt/tau_I (-I' + Ip')           (lambda = 0; the place input lags one step)
//   2 x = clip(alpha (I - eps), 0, 100)
//   3 psi = min(psi' + dt((psi_ss - psi')/tau_psi + (psi_max - 1) sig(beta (x' - x_psi))), psi_max)
//   4 D = D' + dt((1 - D')/tau_D - x'D'F'),  F = F' + dt((U - F')/tau_F + U(1 - F')x')
//   5 Ip = I_max exp(-|p_n - c|^2 / 2d^2)
//   6 y~ = sig(c1 (W'x' - c2))
//   7 y = heading code of theta_n (or the given y: learn.exploration_y = sample)
//   8 e = e' + dt(-e'/tau_e + (y' - y~') y~' (1 - y~') (x) x')
// internally driven iteration (the reward period: R, lambda, the injection P and the rule given)
//   I = I' + dt/tau_I (-I' + lambda psi' sum w x'D'F' + P)
//   x, psi, D, F as 2-4;  W = normalise(W' + dt eta/sigma^2 R e');  e as 8
//   y~ = sig(c1(W'x' - c2)); y: held (Rule::explore), or the replay target with the tag T:
//   y = y~ + sig(c1((W' + T)x' - c2)) (replay_absolute), sig(c1((W' + T)x' - c2)) (replay_difference)
// and the protocol's other operations: the tag T = tag sgn(e') (freeze_tag), n weight updates
// with e frozen (frozen_updates: the published wall procedure), the psi/eligibility reset and the
// reset of the activity between trials.
//
// Other presets' switches are honoured where they have a meaning in this scheme (sigmoid form,
// heading width, weight normalisation).
//
// Cost: the eligibility is stored as scale * E so that its decay is one scalar multiply per step;
// only columns of active place cells (x > 0) enter W x, the outer product and the tag; the
// weight update and normalisation touch only columns whose trace is non-zero.
#pragma once

#include <array>
#include <vector>

#include "common/cpu_dispatch.hpp"
#include "model/network.hpp"

namespace revreplay::model {

// The drive of one iteration.
struct StepDrive {
  // Pose-driven (steps 5 and 7 read the pose) or internally driven (the fields below it).
  bool pose_driven = true;
  double px = 0, py = 0, theta = 0;
  const double* y = nullptr;  // pose-driven: replaces the heading code as y (A); nullptr: heading code
  double reward = 0;          // R of the weight update
  double lambda = 0;          // recurrent gate
  const double* injection = nullptr;  // P (N); nullptr: none
  Rule rule = Rule::explore;
};

class PublishedStepper {
 public:
  // W0: initial weights, column-major A x N (net's size), used as given.
  PublishedStepper(const Network& net, const double* W0);

  // One iteration.
  void step(const StepDrive& d);
  // An exploration iteration at a pose (`y`: see StepDrive::y).
  void step_pose(double px, double py, double theta, const double* y = nullptr) {
    StepDrive d;
    d.px = px;
    d.py = py;
    d.theta = theta;
    d.y = y;
    step(d);
  }

  // T = tag sgn(e') (sgn(0) = 0), the tag of the replay rules.
  void freeze_tag();
  // n updates W = normalise(W + dt eta/sigma^2 R e) with e frozen.
  void frozen_updates(int n, double reward);
  // psi <- psi_ss, e <- 0.
  void reset_psi_elig();
  // I, x, D, F, the place input, y~ and y to their initial values (trial.reset = all).
  void reset_activity();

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
  void eligibility(double* out) const;  // e = scale * E, column-major A x N
  // Throws NumericalError naming the first non-finite value (after `trial`, for the message).
  void check_finite(int trial) const;

 private:
  // (step's body; its own name so that it can be compiled per CPU, common/cpu_dispatch.hpp)
  REVREPLAY_HOT void step_impl(const StepDrive& d);
  template <int NP, int NA>
  inline __attribute__((always_inline)) void step_body(const StepDrive& d);  // (inlined into step_impl: NP, NA = the size, or 0: np_, na_)
  REVREPLAY_HOT void update_column(int j, double cs);
  REVREPLAY_HOT void decay_and_accumulate(const double* g, const double* xp, double dt);

  const Network& net_;
  const Params& p_;
  const int np_, na_;  // the network's size
  // (All sized at construction: a step allocates nothing.)
  std::vector<double> I_, x_, psi_, D_, F_, Ip_;
  std::vector<double> yt_, y_;
  std::vector<double> W_, E_, T_;
  Workspace ws_;  // active columns of x'
  std::vector<unsigned char> touched_;  // columns whose trace may be non-zero
  std::vector<int> touched_list_;
  // Scratch of a step: x', y~', y', g, x D F, y_replay.
  std::vector<double> xp_, ytp_, yp_, g_, xdf_, yrep_;
  int n_touched_ = 0;
  double scale_ = 1.0;   // e = scale_ * E_
};

}  // namespace revreplay::model
