#include "model/published_stepper.hpp"

#include "common/errors.hpp"
#include "common/reduce.hpp"

#include <algorithm>
#include <cmath>

namespace revreplay::model {

PublishedStepper::PublishedStepper(const Network& net, const double* W0)
    : net_(net), p_(net.params()), np_(net.n_place()), na_(net.n_action()), I_(std::size_t(np_)),
      x_(std::size_t(np_)), psi_(std::size_t(np_), p_.psi_ss), D_(std::size_t(np_)), F_(std::size_t(np_)),
      Ip_(std::size_t(np_)), yt_(std::size_t(na_)), y_(std::size_t(na_)), W_(W0, W0 + net.n_syn()),
      E_(std::size_t(net.n_syn()), 0.0), T_(std::size_t(net.n_syn()), 0.0), ws_(net.workspace()),
      touched_(std::size_t(np_), 0), touched_list_(std::size_t(np_)), xp_(std::size_t(np_)), ytp_(std::size_t(na_)),
      yp_(std::size_t(na_)), g_(std::size_t(na_)), xdf_(std::size_t(np_)), yrep_(std::size_t(na_)) {
  reset_activity();
}

void PublishedStepper::check_finite(int trial) const {
  auto fail = [&](const char* what, int i) {
    throw NumericalError(std::string("non-finite ") + what + "[" + std::to_string(i) + "] at the end of trial " +
                         std::to_string(trial) + " [euler-published]");
  };
  for (int j = 0; j < np_; ++j) {
    if (!std::isfinite(I_[j])) fail("I", j);
    if (!std::isfinite(psi_[j])) fail("psi", j);
    if (!std::isfinite(D_[j])) fail("D", j);
    if (!std::isfinite(F_[j])) fail("F", j);
  }
  for (int n = 0; n < np_ * na_; ++n) {
    if (!std::isfinite(W_[n])) fail("W", n);
    if (!std::isfinite(scale_ * E_[n])) fail("e", n);
  }
}

void PublishedStepper::eligibility(double* out) const {
  for (int n = 0; n < np_ * na_; ++n) out[n] = scale_ * E_[n];
}

void PublishedStepper::reset_psi_elig() {
  std::fill(psi_.begin(), psi_.end(), p_.psi_ss);
  std::fill(E_.begin(), E_.end(), 0.0);
  scale_ = 1.0;
  std::fill(touched_.begin(), touched_.end(), 0);
  n_touched_ = 0;
}

void PublishedStepper::reset_activity() {
  std::fill(I_.begin(), I_.end(), 0.0);
  std::fill(x_.begin(), x_.end(), 0.0);
  std::fill(D_.begin(), D_.end(), 1.0);
  std::fill(F_.begin(), F_.end(), p_.U);
  std::fill(Ip_.begin(), Ip_.end(), 0.0);
  std::fill(yt_.begin(), yt_.end(), 0.0);
  std::fill(y_.begin(), y_.end(), 0.0);
}

namespace {
// The column kernels: KA = the action count at compile time (72, the fast path) or 0 (na, at
// run time); the same operations in the same order either way.
constexpr int kA72 = kDefaultAction;

template <int KA>
inline __attribute__((always_inline)) void update_column_body(int na, bool l2, double* w, const double* Ej, double cs) {
  const int kAction = KA > 0 ? KA : na;
  if (!l2) {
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

template <int KA>
inline __attribute__((always_inline)) void accumulate_body(int na, double* Ej, const double* g, double c) {
  const int kAction = KA > 0 ? KA : na;
#pragma omp simd
  for (int i = 0; i < kAction; ++i) Ej[i] += g[i] * c;
}
}  // namespace

// W_:j = normalise(W'_:j + cs E_:j): negatives clipped, then divided by the column's L2 norm
// (l2_clip); one pass to update, clip and accumulate the norm, one to scale.
void PublishedStepper::update_column(int j, double cs) {
  double* w = W_.data() + std::size_t(j) * na_;
  const double* Ej = E_.data() + std::size_t(j) * na_;
  const bool l2 = p_.weight_norm == WeightNorm::l2_clip;
  if (na_ == kA72) update_column_body<kA72>(na_, l2, w, Ej, cs);
  else update_column_body<0>(na_, l2, w, Ej, cs);
}

// e = e' + dt (-e'/tau_e + g (x) x'), with e = scale E: the decay is folded into the scale.
void PublishedStepper::decay_and_accumulate(const double* g, const double* xp, double dt) {
  const double decay = 1.0 - dt / p_.tau_e;
  const double new_scale = scale_ * decay;
  const bool any = ws_.n_active > 0;
  if (new_scale == 0.0 || !std::isfinite(new_scale) || std::fabs(new_scale) < 1e-200) {
    // Materialise and restart the scale (rare: long runs without a reset, or dt = tau_e).
    for (int a = 0; a < n_touched_; ++a) {
      double* Ej = E_.data() + std::size_t(touched_list_[a]) * na_;
      for (int i = 0; i < na_; ++i) Ej[i] *= new_scale;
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
    double* Ej = E_.data() + std::size_t(j) * na_;
    const double c = inv * xj;
    if (na_ == kA72) accumulate_body<kA72>(na_, Ej, g, c);
    else accumulate_body<0>(na_, Ej, g, c);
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
    const double* Ej = E_.data() + std::size_t(j) * na_;
    double* Tj = T_.data() + std::size_t(j) * na_;
    for (int i = 0; i < na_; ++i) {
      const double e = scale_ * Ej[i];
      Tj[i] = e > 0 ? p_.tag : (e < 0 ? -p_.tag : 0.0);
    }
  }
}

void PublishedStepper::step(const StepDrive& d) { step_impl(d); }

// The iteration for the published size (100 place cells, 72 action cells: constant trip counts)
// or any other (run-time counts); the same operations in the same order.
void PublishedStepper::step_impl(const StepDrive& d) {
  if (np_ == kDefaultGrid * kDefaultGrid && na_ == kDefaultAction) step_body<kDefaultGrid * kDefaultGrid, kDefaultAction>(d);
  else step_body<0, 0>(d);
}

template <int NP, int NA>
inline __attribute__((always_inline)) void PublishedStepper::step_body(const StepDrive& d) {
  const Params& p = p_;
  const double dt = p.dt;

  // Previous values x', D', F' are needed by steps 3, 4, the recurrent input and the
  // eligibility; keep x' (the only one overwritten before its last use).
  const int kPlace = NP > 0 ? NP : np_, kAction = NA > 0 ? NA : na_;
  for (int j = 0; j < kPlace; ++j) xp_[j] = x_[j];
  for (int i = 0; i < kAction; ++i) ytp_[i] = yt_[i];
  for (int i = 0; i < kAction; ++i) yp_[i] = y_[i];
  const std::vector<double>& xp = xp_;
  const double* ytp = ytp_.data();
  const double* yp = yp_.data();

  // g = (y' - y~') y~' (1 - y~'), the postsynaptic factor of step 8 (same in both kinds).
  double* g = g_.data();
  for (int i = 0; i < kAction; ++i) g[i] = (yp[i] - ytp[i]) * ytp[i] * (1.0 - ytp[i]);

  // ---- 1. I
  if (d.pose_driven) {
    for (int j = 0; j < kPlace; ++j) I_[j] = I_[j] + dt / p.tau_I * (-I_[j] + Ip_[j]);
  } else {
    const double* inj = d.injection;
    const double lambda = d.lambda;
    double* xdf = xdf_.data();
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
    const double* yrep = yrep_.data();
    net_.action_replay(W_.data(), T_.data(), xp.data(), ws_, yrep_.data());
    for (int a = 0; a < n_touched_; ++a) update_column(touched_list_[a], c * scale_);
    if (d.rule == Rule::replay_absolute)
      for (int i = 0; i < kAction; ++i) y_[i] = yt_[i] + yrep[i];  // y - y~ = y_replay
    else if (d.rule == Rule::replay_difference)
      for (int i = 0; i < kAction; ++i) y_[i] = yrep[i];
    // else: the RL rule with the held y
  }
  // ---- 8. e (x', y', y~'), both kinds
  decay_and_accumulate(g, xp.data(), dt);
}

}  // namespace revreplay::model
