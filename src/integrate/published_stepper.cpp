#include "integrate/published_stepper.hpp"

#include "common/errors.hpp"
#include "common/reduce.hpp"

#include <algorithm>
#include <cmath>

namespace revreplay::integrate {

using model::kAction;
using model::kPlace;
using model::kSyn;

PublishedStepper::PublishedStepper(const model::Network& net, const double* W0)
    : net_(net), p_(net.params()), W_(W0, W0 + kSyn), E_(kSyn, 0.0), T_(kSyn, 0.0),
      mech_(model::replay::mechanism(p_)), replay_on_(model::replay::replay_on(p_)) {
  I_.fill(0.0);
  x_.fill(0.0);
  psi_.fill(p_.psi_ss);
  D_.fill(1.0);
  F_.fill(p_.U);
  Ip_.fill(0.0);
  yt_.fill(0.0);
  y_.fill(0.0);
}

void PublishedStepper::check_finite(int trial) const {
  auto fail = [&](const char* what, int i) {
    throw NumericalError(std::string("non-finite ") + what + "[" + std::to_string(i) + "] at the end of trial " +
                         std::to_string(trial) + " [euler-published]");
  };
  for (int j = 0; j < kPlace; ++j) {
    if (!std::isfinite(I_[j])) fail("I", j);
    if (!std::isfinite(psi_[j])) fail("psi", j);
    if (!std::isfinite(D_[j])) fail("D", j);
    if (!std::isfinite(F_[j])) fail("F", j);
  }
  for (int n = 0; n < kSyn; ++n) {
    if (!std::isfinite(W_[n])) fail("W", n);
    if (!std::isfinite(scale_ * E_[n])) fail("e", n);
  }
}

void PublishedStepper::eligibility(double* out) const {
  for (int n = 0; n < kSyn; ++n) out[n] = scale_ * E_[n];
}

void PublishedStepper::reset_psi_elig() {
  psi_.fill(p_.psi_ss);
  std::fill(E_.begin(), E_.end(), 0.0);
  scale_ = 1.0;
  touched_.fill(false);
  n_touched_ = 0;
  path_.clear();
}

void PublishedStepper::reset_trial() {
  reset_psi_elig();
  in_reward_ = false;
  frozen_ = false;
  prev_reward_ = 0;
  if (p_.trial_reset == model::TrialReset::all) {
    I_.fill(0.0);
    x_.fill(0.0);
    D_.fill(1.0);
    F_.fill(p_.U);
    Ip_.fill(0.0);
    yt_.fill(0.0);
    y_.fill(0.0);
  }
}

// W_:j = normalise(W'_:j + cs E_:j): negatives clipped, then divided by the column's L2 norm
// (l2_clip); one pass to update, clip and accumulate the norm, one to scale.
void PublishedStepper::update_column(int j, double cs) {
  double* w = W_.data() + std::size_t(j) * kAction;
  const double* Ej = E_.data() + std::size_t(j) * kAction;
  if (p_.weight_norm != model::WeightNorm::l2_clip) {
#pragma omp simd
    for (int i = 0; i < kAction; ++i) w[i] += cs * Ej[i];
    return;
  }
#pragma omp simd
  for (int i = 0; i < kAction; ++i) w[i] = std::max(w[i] + cs * Ej[i], 0.0);
  const double n2 = common::fixed_sum(kAction, [&](int i) { return w[i] * w[i]; });
  if (n2 > 0) {
    const double inv = 1.0 / std::sqrt(n2);
#pragma omp simd
    for (int i = 0; i < kAction; ++i) w[i] *= inv;
  }
}

// e = e' + dt (-e'/tau_e + g (x) x'), with e = scale E: the decay is folded into the scale.
void PublishedStepper::decay_and_accumulate(const double* g, const double* xp, double dt) {
  const double decay = 1.0 - dt / p_.tau_e;
  const double new_scale = scale_ * decay;
  const bool any = ws_.n_active > 0;
  if (new_scale == 0.0 || !std::isfinite(new_scale) || std::fabs(new_scale) < 1e-200) {
    // Materialise and restart the scale (rare: long runs without a reset, or dt = tau_e).
    for (int a = 0; a < n_touched_; ++a) {
      double* Ej = E_.data() + std::size_t(touched_list_[a]) * kAction;
      for (int i = 0; i < kAction; ++i) Ej[i] *= new_scale;
    }
    scale_ = 1.0;
  } else {
    scale_ = new_scale;
  }
  if (!any) return;
  const double inv = dt / scale_;
  for (int a = 0; a < ws_.n_active; ++a) {
    const int j = ws_.active[a];
    const double xj = xp[j];  // x' (rates of the previous iteration)
    if (!touched_[j]) {
      touched_[j] = true;
      touched_list_[n_touched_++] = j;
    }
    double* Ej = E_.data() + std::size_t(j) * kAction;
    const double c = inv * xj;
#pragma omp simd
    for (int i = 0; i < kAction; ++i) Ej[i] += g[i] * c;
  }
}

void PublishedStepper::wall_updates() {
  const double dt = p_.dt;
  const int n = int(std::lround(p_.wall_reward_duration / dt));
  const double c = dt * (p_.eta / (p_.sigma * p_.sigma)) * -1.0;
  for (int k = 0; k < n; ++k)
    for (int a = 0; a < n_touched_; ++a) update_column(touched_list_[a], c * scale_);
  reset_psi_elig();
}

// At the reward onset: the mechanism's injections for this period, from the path so far.
void PublishedStepper::plan_replay() {
  plan_.clear();
  if (replay_on_) mech_.plan(p_, path_, draws_, plan_);
  seg_ = 0;
  window_k_ = 0;
  input_seg_ = -1;
  injecting_ = false;
}

// The place input the plan injects on this reward iteration (nullptr: none), and the injection
// events. The window is the published comparison start < t_r < end over the whole plan (for
// reverse exactly the published 1 < t_r < 1.1); inside it, the k-th iteration injects the segment
// under its slot's midpoint start + (k + 1/2) dt (the last segment takes any iteration the
// window's end adds), so that back-to-back segments get their share of iterations however t_r
// rounds at their edges.
const double* PublishedStepper::injection(StepEvents& ev) {
  const int n = plan_.size();
  const bool window = n > 0 && t_r_ > plan_[0].start && t_r_ < plan_[n - 1].start + plan_[n - 1].length;
  if (window && !injecting_) ev.injection_start = true;
  if (!window && injecting_) ev.injection_end = true;
  injecting_ = window;
  if (!window) return nullptr;
  const double mid = plan_[0].start + (double(window_k_++) + 0.5) * p_.dt;
  while (seg_ + 1 < n && mid >= plan_[seg_ + 1].start) ++seg_;
  const model::replay::Segment& s = plan_[seg_];
  if (seg_ + 1 < n && mid >= s.start + s.length) return nullptr;  // between two segments
  if (s.cell == model::replay::kOnsetPose) return Ip_.data();
  if (input_seg_ != seg_) {
    net_.place_input(net_.centre_x(s.cell), net_.centre_y(s.cell), cell_input_.data());
    input_seg_ = seg_;
  }
  return cell_input_.data();
}

StepEvents PublishedStepper::step(double px, double py, double theta, int reward, const double* sample_y) {
  return step_impl(px, py, theta, reward, sample_y);
}

StepEvents PublishedStepper::step_impl(double px, double py, double theta, int reward, const double* sample_y) {
  StepEvents ev;
  const model::Params& p = p_;
  const double dt = p.dt;

  if (reward < 0) {
    if (prev_reward_ >= 0) {
      in_reward_ = false;
      wall_updates();
      frozen_ = true;
      ev.wall = true;
    }
    prev_reward_ = reward;
    return ev;
  }
  prev_reward_ = reward;
  if (frozen_) frozen_ = false;  // a trajectory row with R >= 0 after a wall run

  // Previous values x', D', F' are needed by steps 3, 4, the recurrent input and the
  // eligibility; keep x' (the only one overwritten before its last use).
  std::array<double, kPlace> xp = x_;
  std::array<double, kAction> ytp = yt_, yp = y_;

  // g = (y' - y~') y~' (1 - y~'), the postsynaptic factor of step 8 (same in both phases).
  std::array<double, kAction> g;
  for (int i = 0; i < kAction; ++i) g[i] = (yp[i] - ytp[i]) * ytp[i] * (1.0 - ytp[i]);

  const bool reward_phase = reward > 0;
  if (reward_phase && !in_reward_) {
    in_reward_ = true;
    t_r_ = 0.0;
    plan_replay();
    ev.reward_on = true;
    // Tag T = 0.1 sgn(e') (sgn(0) = 0): only touched columns can be non-zero.
    std::fill(T_.begin(), T_.end(), 0.0);
    for (int a = 0; a < n_touched_; ++a) {
      const int j = touched_list_[a];
      const double* Ej = E_.data() + std::size_t(j) * kAction;
      double* Tj = T_.data() + std::size_t(j) * kAction;
      for (int i = 0; i < kAction; ++i) {
        const double e = scale_ * Ej[i];
        Tj[i] = e > 0 ? p.tag : (e < 0 ? -p.tag : 0.0);
      }
    }
  }

  // ---- 1. I
  if (!reward_phase) {
    for (int j = 0; j < kPlace; ++j) I_[j] = I_[j] + dt / p.tau_I * (-I_[j] + Ip_[j]);
  } else {
    t_r_ += dt;
    const double* inj = injection(ev);
    const double lambda = (replay_on_ || p.recurrent_without_replay) ? 1.0 : 0.0;
    std::array<double, kPlace> xdf;
    for (int k = 0; k < kPlace; ++k) xdf[k] = xp[k] * D_[k] * F_[k];
    for (int j = 0; j < kPlace; ++j) {
      double syn = 0;
      for (int m = 0; m < net_.n_neighbours(j); ++m) syn += net_.neighbour_weight(j, m) * xdf[net_.neighbour(j, m)];
      const double P = inj ? inj[j] : 0.0;
      I_[j] = I_[j] + dt / p.tau_I * (-I_[j] + lambda * psi_[j] * syn + P);
    }
  }
  // ---- 2. x (new I)
  net_.rate(I_.data(), x_.data());
  // ---- 3. psi (x'); silent cells have a constant sigmoid
  {
    const double amp = p.psi_max - 1.0, beta = p.psi_beta, xh = p.psi_x_half;
    const double ss = p.psi_ss, tau = p.tau_psi, cap = p.psi_max;
    double* psi = psi_.data();
    const double* x1 = xp.data();
#pragma omp simd
    for (int j = 0; j < kPlace; ++j) {
      const double s = amp * common::vlogistic(beta * (x1[j] - xh));
      psi[j] = std::min(psi[j] + dt * ((ss - psi[j]) / tau + s), cap);
    }
  }
  // ---- 4. D, F (x', D', F')
  for (int k = 0; k < kPlace; ++k) {
    const double d = D_[k], f = F_[k];
    D_[k] = d + dt * ((1.0 - d) / p.tau_D - xp[k] * d * f);
    F_[k] = f + dt * ((p.U - f) / p.tau_F + p.U * (1.0 - f) * xp[k]);
  }

  // Active columns of x' (W'x' and the outer product use x').
  net_.collect_active(xp.data(), ws_);

  if (!reward_phase) {
    // ---- 5. place input at the current pose; the path records its nearest cell
    net_.place_input(px, py, Ip_.data());
    path_.visit(net_.nearest_cell(px, py));
    // ---- 6. y~ = sig(c1 (W'x' - c2))
    net_.action_mean(W_.data(), xp.data(), ws_, yt_.data());
    // ---- 7. y
    if (p.exploration_y == model::ExplorationY::sample && sample_y)
      std::copy(sample_y, sample_y + kAction, y_.begin());
    else
      net_.heading_code(theta, y_.data());
  } else {
    // W = normalise(W' + dt eta/sigma^2 R e') on touched columns (W' kept for y~ and y_replay).
    const double c = dt * (p.eta / (p.sigma * p.sigma)) * double(reward);
    // y~ and y_replay need W'; compute them before updating W.
    net_.action_mean(W_.data(), xp.data(), ws_, yt_.data());
    std::array<double, kAction> yrep;
    net_.action_replay(W_.data(), T_.data(), xp.data(), ws_, yrep.data());
    for (int a = 0; a < n_touched_; ++a) update_column(touched_list_[a], c * scale_);
    const bool supervised = p.goal_rule == model::GoalRule::target_throughout ||
                            (replay_on_ && !plan_.empty() && t_r_ > plan_[0].start);
    if (supervised) {
      if (p.replay_target == model::ReplayTarget::absolute)
        for (int i = 0; i < kAction; ++i) y_[i] = yt_[i] + yrep[i];  // y - y~ = y_replay
      else
        for (int i = 0; i < kAction; ++i) y_[i] = yrep[i];
    }  // else: the RL rule with the held y
  }
  // ---- 8. e (x', y', y~'), both phases
  decay_and_accumulate(g.data(), xp.data(), dt);

  if (reward_phase && t_r_ > p.reward_duration) {
    reset_psi_elig();
    in_reward_ = false;
    injecting_ = false;
    ev.reset = true;
  }
  return ev;
}

}  // namespace revreplay::integrate
