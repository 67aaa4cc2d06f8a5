#include "model/published_stepper.hpp"

#include "common/errors.hpp"
#include "common/reduce.hpp"

#include <algorithm>
#include <cmath>

namespace revreplay::model {

PublishedStepper::PublishedStepper(const Network& net, const double* W0)
    : net_(net), p_(net.params()), W_(W0, W0 + kSyn), E_(kSyn, 0.0), T_(kSyn, 0.0) {
  psi_.fill(p_.psi_ss);
  reset_activity();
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
}

void PublishedStepper::reset_activity() {
  I_.fill(0.0);
  x_.fill(0.0);
  D_.fill(1.0);
  F_.fill(p_.U);
  Ip_.fill(0.0);
  yt_.fill(0.0);
  y_.fill(0.0);
}

// W_:j = normalise(W'_:j + cs E_:j): negatives clipped, then divided by the column's L2 norm
// (l2_clip); one pass to update, clip and accumulate the norm, one to scale.
void PublishedStepper::update_column(int j, double cs) {
  double* w = W_.data() + std::size_t(j) * kAction;
  const double* Ej = E_.data() + std::size_t(j) * kAction;
  if (p_.weight_norm != WeightNorm::l2_clip) {
#pragma omp simd
    for (int i = 0; i < kAction; ++i) w[i] += cs * Ej[i];
    return;
  }
#pragma omp simd
  for (int i = 0; i < kAction; ++i) w[i] = std::max(w[i] + cs * Ej[i], 0.0);
  const double norm = common::safe_norm(kAction, [&](int i) { return w[i]; });
  if (norm > 0) {
    const double inv = 1.0 / norm;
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

void PublishedStepper::frozen_updates(int n, double reward) {
  const double c = p_.dt * (p_.eta / (p_.sigma * p_.sigma)) * reward;
  for (int k = 0; k < n; ++k)
    for (int a = 0; a < n_touched_; ++a) update_column(touched_list_[a], c * scale_);
}

// T = tag sgn(e') (sgn(0) = 0): only touched columns can be non-zero.
void PublishedStepper::freeze_tag() {
  std::fill(T_.begin(), T_.end(), 0.0);
  for (int a = 0; a < n_touched_; ++a) {
    const int j = touched_list_[a];
    const double* Ej = E_.data() + std::size_t(j) * kAction;
    double* Tj = T_.data() + std::size_t(j) * kAction;
    for (int i = 0; i < kAction; ++i) {
      const double e = scale_ * Ej[i];
      Tj[i] = e > 0 ? p_.tag : (e < 0 ? -p_.tag : 0.0);
    }
  }
}

void PublishedStepper::step(const StepDrive& d) { step_impl(d); }

void PublishedStepper::step_impl(const StepDrive& d) {
  const Params& p = p_;
  const double dt = p.dt;

  // Previous values x', D', F' are needed by steps 3, 4, the recurrent input and the
  // eligibility; keep x' (the only one overwritten before its last use).
  std::array<double, kPlace> xp = x_;
  std::array<double, kAction> ytp = yt_, yp = y_;

  // g = (y' - y~') y~' (1 - y~'), the postsynaptic factor of step 8 (same in both kinds).
  std::array<double, kAction> g;
  for (int i = 0; i < kAction; ++i) g[i] = (yp[i] - ytp[i]) * ytp[i] * (1.0 - ytp[i]);

  // ---- 1. I
  if (d.pose_driven) {
    for (int j = 0; j < kPlace; ++j) I_[j] = I_[j] + dt / p.tau_I * (-I_[j] + Ip_[j]);
  } else {
    const double* inj = d.injection;
    const double lambda = d.lambda;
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
    const double dd = D_[k], f = F_[k];
    D_[k] = dd + dt * ((1.0 - dd) / p.tau_D - xp[k] * dd * f);
    F_[k] = f + dt * ((p.U - f) / p.tau_F + p.U * (1.0 - f) * xp[k]);
  }

  // Active columns of x' (W'x' and the outer product use x').
  net_.collect_active(xp.data(), ws_);

  if (d.pose_driven) {
    // ---- 5. place input at the current pose
    net_.place_input(d.px, d.py, Ip_.data());
    // ---- 6. y~ = sig(c1 (W'x' - c2))
    net_.action_mean(W_.data(), xp.data(), ws_, yt_.data());
    // ---- 7. y
    if (d.y) std::copy(d.y, d.y + kAction, y_.begin());
    else net_.heading_code(d.theta, y_.data());
  } else {
    // W = normalise(W' + dt eta/sigma^2 R e') on touched columns (W' kept for y~ and y_replay).
    const double c = dt * (p.eta / (p.sigma * p.sigma)) * d.reward;
    // y~ and y_replay need W'; compute them before updating W.
    net_.action_mean(W_.data(), xp.data(), ws_, yt_.data());
    std::array<double, kAction> yrep;
    net_.action_replay(W_.data(), T_.data(), xp.data(), ws_, yrep.data());
    for (int a = 0; a < n_touched_; ++a) update_column(touched_list_[a], c * scale_);
    if (d.rule == Rule::replay_absolute)
      for (int i = 0; i < kAction; ++i) y_[i] = yt_[i] + yrep[i];  // y - y~ = y_replay
    else if (d.rule == Rule::replay_difference)
      for (int i = 0; i < kAction; ++i) y_[i] = yrep[i];
    // else: the RL rule with the held y
  }
  // ---- 8. e (x', y', y~'), both kinds
  decay_and_accumulate(g.data(), xp.data(), dt);
}

}  // namespace revreplay::model
