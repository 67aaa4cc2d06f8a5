#include "model/network.hpp"

#include "common/reduce.hpp"
#include "common/vmath.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numbers>

namespace revreplay::model {

namespace {
constexpr double kPi = std::numbers::pi;

}  // namespace

Network::Network(const Params& p) : p_(p) {
  if (p_.inhibition) {
    L_.inh = 4 * kPlace;
    L_.head = 4 * kPlace + 1;
    L_.e = L_.head;
    L_.W = L_.head + kSyn;
    L_.size = L_.head + 2 * kSyn;
  }
  for (int c = 0; c < kGrid; ++c) cx_[c] = (c - 4.5) * p_.grid_spacing;  // col 0 west
  for (int r = 0; r < kGrid; ++r) cy_[r] = (4.5 - r) * p_.grid_spacing;  // row 0 north
  for (int i = 0; i < kAction; ++i) {
    angle_[i] = i * (5.0 * kPi / 180.0);
    cos_[i] = std::cos(angle_[i]);
    sin_[i] = std::sin(angle_[i]);
  }
  // Eight-neighbour stencil, ascending index (the order of a dense row product).
  for (int j = 0; j < kPlace; ++j) {
    const int r = j / kGrid, c = j % kGrid;
    int n = 0;
    for (int dr = -1; dr <= 1; ++dr)
      for (int dc = -1; dc <= 1; ++dc) {
        if (dr == 0 && dc == 0) continue;
        const int rr = r + dr, cc = c + dc;
        if (rr < 0 || rr >= kGrid || cc < 0 || cc >= kGrid) continue;
        nb_[j][n++] = rr * kGrid + cc;
      }
    nn_[j] = n;
    std::sort(nb_[j].begin(), nb_[j].begin() + n);
    const double w = p_.recurrent_weight * (p_.recurrent_norm == RecurrentNorm::row_sum8 ? 8.0 / n : 1.0);
    for (int m = 0; m < n; ++m) nw_[j][m] = w;
  }
  const double td = p_.theta_d_deg * kPi / 180.0;
  code_den_ = p_.heading_width == HeadingWidth::theta_d ? td * td : 2.0 * td * td;
}

namespace {
REVREPLAY_HOT void place_input_kernel(double px, double py, double k, double amp, const double* cx, const double* cy,
                                      double* out) {
  double ex[kGrid], ey[kGrid];
#pragma omp simd
  for (int c = 0; c < kGrid; ++c) {
    const double d = px - cx[c];
    ex[c] = common::vexp(-d * d * k);
  }
#pragma omp simd
  for (int r = 0; r < kGrid; ++r) {
    const double d = py - cy[r];
    ey[r] = amp * common::vexp(-d * d * k);
  }
  for (int r = 0; r < kGrid; ++r)
#pragma omp simd
    for (int c = 0; c < kGrid; ++c) out[r * kGrid + c] = ey[r] * ex[c];
}
}  // namespace

int Network::nearest_cell(double x, double y) const {
  // The nearest centres change at the multiples of the spacing (centres at (c - 4.5) spacing).
  const int col = std::clamp(int(std::floor(x / p_.grid_spacing + 0.5 * kGrid)), 0, kGrid - 1);
  const int row = std::clamp(int(std::floor(0.5 * kGrid - y / p_.grid_spacing)), 0, kGrid - 1);
  return row * kGrid + col;
}

void Network::place_input(double px, double py, double* out) const {
  place_input_kernel(px, py, 1.0 / (2.0 * p_.field_width * p_.field_width), p_.I_place_max, cx_.data(), cy_.data(), out);
}

namespace {
// (A file-local kernel: GCC 12 cannot call target_clones member functions from other files.)
REVREPLAY_HOT void heading_code_kernel(double th, double inv, const double* angle, double* out) {
#pragma omp simd
  for (int i = 0; i < kAction; ++i) {
    double d = th - angle[i];  // in (-2pi, 2pi): wrap to (-pi, pi]
    d = d > kPi ? d - 2 * kPi : d;
    d = d <= -kPi ? d + 2 * kPi : d;
    out[i] = common::vexp(-d * d * inv);
  }
}
}  // namespace

void Network::heading_code(double theta, double* out) const {
  double th = std::fmod(theta, 2 * kPi);
  if (th < 0) th += 2 * kPi;
  heading_code_kernel(th, 1.0 / code_den_, angle_.data(), out);
}

void Network::rate(const double* I, double* x) const {
#pragma omp simd
  for (int j = 0; j < kPlace; ++j)
    x[j] = std::clamp(p_.alpha * (I[j] - p_.epsilon), 0.0, p_.rate_max);
}

double Network::sigmoid_arg(double wx) const {
  return p_.sigmoid == Sigmoid::midpoint ? p_.c1 * (wx - p_.c2) : p_.c1 * wx + p_.c2;
}


int Network::collect_active(const double* x, Workspace& ws) const {
  int n = 0;
  for (int j = 0; j < kPlace; ++j)
    if (x[j] > 0.0) ws.active[n++] = j;
  ws.n_active = n;
  return n;
}

void Network::action_mean(const double* W, const double* x, Workspace& ws, double* ytilde) const {
  for (int a = 0; a < ws.n_active; ++a) ws.wcol[a] = W + std::size_t(ws.active[a]) * kAction;
  action_mean_cols(x, ws, ytilde);
}

void Network::action_replay(const double* W, const double* T, const double* x, Workspace& ws,
                            double* yrep) const {
  for (int a = 0; a < ws.n_active; ++a) ws.wcol[a] = W + std::size_t(ws.active[a]) * kAction;
  action_replay_cols(T, x, ws, yrep);
}

void Network::action_mean_cols(const double* x, const Workspace& ws, double* ytilde) const {
  double acc[kAction] = {};
  const bool clip = p_.weight_norm == WeightNorm::l2_clip;
  // Four columns per pass over acc (the passes are store-bound); each element still adds the
  // columns one at a time in their order, so the sums are the same.
  int a = 0;
  for (; a + 4 <= ws.n_active; a += 4) {
    const double x0 = x[ws.active[a]], x1 = x[ws.active[a + 1]], x2 = x[ws.active[a + 2]], x3 = x[ws.active[a + 3]];
    const double *w0 = ws.wcol[a], *w1 = ws.wcol[a + 1], *w2 = ws.wcol[a + 2], *w3 = ws.wcol[a + 3];
    if (clip) {
#pragma omp simd
      for (int i = 0; i < kAction; ++i)
        acc[i] = (((acc[i] + std::max(w0[i], 0.0) * x0) + std::max(w1[i], 0.0) * x1) + std::max(w2[i], 0.0) * x2) +
                 std::max(w3[i], 0.0) * x3;
    } else {
#pragma omp simd
      for (int i = 0; i < kAction; ++i) acc[i] = (((acc[i] + w0[i] * x0) + w1[i] * x1) + w2[i] * x2) + w3[i] * x3;
    }
  }
  for (; a < ws.n_active; ++a) {
    const double xj = x[ws.active[a]];
    const double* w = ws.wcol[a];
    if (clip) {
#pragma omp simd
      for (int i = 0; i < kAction; ++i) acc[i] += std::max(w[i], 0.0) * xj;
    } else {
#pragma omp simd
      for (int i = 0; i < kAction; ++i) acc[i] += w[i] * xj;
    }
  }
  const double c1 = p_.c1, off = p_.sigmoid == Sigmoid::midpoint ? -p_.c1 * p_.c2 : p_.c2;
#pragma omp simd
  for (int i = 0; i < kAction; ++i) ytilde[i] = common::vlogistic(c1 * acc[i] + off);
}

void Network::action_replay_cols(const double* T, const double* x, const Workspace& ws, double* yrep) const {
  double acc[kAction] = {};
  const bool clip = p_.weight_norm == WeightNorm::l2_clip;
  int a = 0;  // two columns per pass, in order (as action_mean_cols)
  for (; a + 2 <= ws.n_active; a += 2) {
    const int j0 = ws.active[a], j1 = ws.active[a + 1];
    const double x0 = x[j0], x1 = x[j1];
    const double *w0 = ws.wcol[a], *w1 = ws.wcol[a + 1];
    const double *t0 = T + std::size_t(j0) * kAction, *t1 = T + std::size_t(j1) * kAction;
    if (clip) {
#pragma omp simd
      for (int i = 0; i < kAction; ++i)
        acc[i] = (acc[i] + (std::max(w0[i], 0.0) + t0[i]) * x0) + (std::max(w1[i], 0.0) + t1[i]) * x1;
    } else {
#pragma omp simd
      for (int i = 0; i < kAction; ++i) acc[i] = (acc[i] + (w0[i] + t0[i]) * x0) + (w1[i] + t1[i]) * x1;
    }
  }
  for (; a < ws.n_active; ++a) {
    const int j = ws.active[a];
    const double xj = x[j];
    const double* w = ws.wcol[a];
    const double* t = T + std::size_t(j) * kAction;
    if (clip) {
#pragma omp simd
      for (int i = 0; i < kAction; ++i) acc[i] += (std::max(w[i], 0.0) + t[i]) * xj;
    } else {
#pragma omp simd
      for (int i = 0; i < kAction; ++i) acc[i] += (w[i] + t[i]) * xj;
    }
  }
  const double c1 = p_.c1, off = p_.sigmoid == Sigmoid::midpoint ? -p_.c1 * p_.c2 : p_.c2;
#pragma omp simd
  for (int i = 0; i < kAction; ++i) yrep[i] = common::vlogistic(c1 * acc[i] + off);
}

void Network::population_vector(const double* y, double& angle, double& magnitude) const {
  double s = 0, c = 0;
  for (int i = 0; i < kAction; ++i) {
    s += y[i] * sin_[i];
    c += y[i] * cos_[i];
  }
  angle = std::atan2(s, c);
  if (angle < 0) angle += 2 * kPi;
  magnitude = std::sqrt(s * s + c * c);
}

void Network::initial_state(double* s, const double* W0) const {
  std::fill(s, s + L_.size, 0.0);
  for (int j = 0; j < kPlace; ++j) {
    s[L_.I + j] = 0.0;
    s[L_.D + j] = 1.0;
    s[L_.F + j] = p_.U;
    s[L_.psi + j] = p_.psi_ss;
  }
  std::copy(W0, W0 + kSyn, s + L_.W);
}

void Network::clamp_bounds(double* s) const {
  for (int k = 0; k < kPlace; ++k) {
    s[L_.psi + k] = std::min(s[L_.psi + k], p_.psi_max);
    s[L_.D + k] = std::clamp(s[L_.D + k], 0.0, 1.0);
    s[L_.F + k] = std::clamp(s[L_.F + k], 0.0, 1.0);
  }
}

void Network::normalise_weights(double* W, bool initial) const {
  for (int j = 0; j < kPlace; ++j) {
    double* w = W + std::size_t(j) * kAction;
    if (p_.weight_norm == WeightNorm::l2_clip) {
      double n2 = 0;
      for (int i = 0; i < kAction; ++i) {
        if (w[i] < 0) w[i] = 0;
        n2 += w[i] * w[i];
      }
      // Squares that overflow or underflow (weights of 1e200 or 1e-200 from a file): the scaled norm.
      const double n = (n2 >= DBL_MIN && n2 <= DBL_MAX) ? std::sqrt(n2) : common::safe_norm(kAction, [&](int i) { return w[i]; });
      if (n > 0)
        for (int i = 0; i < kAction; ++i) w[i] /= n;
    } else if (initial) {
      double s = 0;
      for (int i = 0; i < kAction; ++i) s += w[i];
      if (s != 0)
        for (int i = 0; i < kAction; ++i) w[i] /= s;
    }
  }
}

ColumnMap Network::full_columns(const double* frozen_W) const {
  ColumnMap c;
  c.n = kPlace;
  c.e = L_.e;
  c.W = frozen_W ? -1 : L_.W;
  c.W_const = frozen_W;
  return c;
}

void Network::rhs(const double* s, double* out, const Drive& dr, Workspace& ws, const double* frozen_W) const {
  rhs(s, out, dr, ws, full_columns(frozen_W));
}

void Network::rhs(const double* s, double* out, const Drive& dr, Workspace& ws, const ColumnMap& cols) const {
  if (dr.frozen) {
    std::fill(out, out + cols.e + std::size_t(cols.n) * kAction, 0.0);
  } else {
    if (cols.D >= 0) compact_place_rhs(s, out, dr, ws, cols);
    else place_cells_rhs(s, out, dr, ws);
    action_factor(s, dr, ws, cols);
    eligibility_rhs(s, out, ws, cols);
  }
  if (cols.W >= 0) weights_rhs(s, out, dr, cols);
}

// tau_I dI/dt, dD/dt, dF/dt, dpsi/dt (and the inhibition) for all 100 cells; leaves the rates in ws.x.
void Network::place_cells_rhs(const double* s, double* out, const Drive& dr, Workspace& ws) const {
  const Params& p = p_;
  const double* I = s + L_.I;
  const double* D = s + L_.D;
  const double* F = s + L_.F;
  const double* psi = s + L_.psi;
  double* dI = out + L_.I;
  double* dD = out + L_.D;
  double* dF = out + L_.F;
  double* dpsi = out + L_.psi;
  rate(I, ws.x.data());
  const double* x = ws.x.data();
  for (int k = 0; k < kPlace; ++k) ws.xdf[k] = x[k] * D[k] * F[k];
  if (dr.lambda != 0.0) {
    for (int j = 0; j < kPlace; ++j) {
      double acc = 0;
      for (int m = 0; m < nn_[j]; ++m) acc += nw_[j][m] * ws.xdf[nb_[j][m]];
      ws.syn[j] = dr.lambda * acc;
    }
  } else {
    ws.syn.fill(0.0);
  }
  const double inh = L_.inh >= 0 ? s[L_.inh] : 0.0;
  const double inv_tau_I = 1.0 / p.tau_I;
  for (int j = 0; j < kPlace; ++j)
    dI[j] = (-I[j] + std::min(psi[j], p.psi_max) * ws.syn[j] + dr.place_input[j] - inh) * inv_tau_I;
  if (L_.inh >= 0) {
    double sx = 0;
    for (int k = 0; k < kPlace; ++k) sx += x[k];
    out[L_.inh] = (-inh + p.w_inh * sx) / p.tau_inh;
  }
#pragma omp simd
  for (int k = 0; k < kPlace; ++k) {
    dD[k] = (1.0 - D[k]) / p.tau_D - ws.xdf[k];
    dF[k] = (p.U - F[k]) / p.tau_F + p.U * (1.0 - F[k]) * x[k];
    dpsi[k] = psi_drive(psi[k], x[k]);
  }
  for (int k = 0; k < kPlace; ++k)  // psi <= psi_max
    if (dr.psi_capped ? dr.psi_capped[k] != 0 : (psi[k] >= p.psi_max && dpsi[k] > 0)) dpsi[k] = 0;
}

// The same without recurrent input (lambda = 0), over a compact block: I of every cell, then D,
// F, psi of the slotted cells (the caller keeps every firing cell slotted).
void Network::compact_place_rhs(const double* s, double* out, const Drive& dr, Workspace& ws,
                                const ColumnMap& cols) const {
  const Params& p = p_;
  const double* I = s + L_.I;
  double* dI = out + L_.I;
  rate(I, ws.x.data());
  const double* x = ws.x.data();
  const double inh = cols.inh >= 0 ? s[cols.inh] : 0.0;
  const double inv_tau_I = 1.0 / p.tau_I;
#pragma omp simd
  for (int j = 0; j < kPlace; ++j) dI[j] = (-I[j] + dr.place_input[j] - inh) * inv_tau_I;
  if (cols.inh >= 0) {
    double sx = 0;
    for (int k = 0; k < kPlace; ++k) sx += x[k];
    out[cols.inh] = (-inh + p.w_inh * sx) / p.tau_inh;
  }
  const double* D = s + cols.D;
  const double* F = s + cols.F;
  const double* psi = s + cols.psi;
  for (int sl = 0; sl < cols.n; ++sl) {
    const int k = cols.cell_of(sl);
    const double xk = x[k];
    out[cols.D + sl] = (1.0 - D[sl]) / p.tau_D - xk * D[sl] * F[sl];
    out[cols.F + sl] = (p.U - F[sl]) / p.tau_F + p.U * (1.0 - F[sl]) * xk;
    double dpsi = psi_drive(psi[sl], xk);
    if (dr.psi_capped ? dr.psi_capped[k] != 0 : (psi[sl] >= p.psi_max && dpsi > 0)) dpsi = 0;
    out[cols.psi + sl] = dpsi;
  }
}

// The active cells, their weight columns, y~ and the postsynaptic factor g of the eligibility.
void Network::action_factor(const double* s, const Drive& dr, Workspace& ws, const ColumnMap& cols) const {
  const double* x = ws.x.data();
  collect_active(x, ws);
  for (int a = 0; a < ws.n_active; ++a) {
    const int j = ws.active[a];
    const int sl = cols.slot_of(j);
    ws.wcol[a] = (cols.W >= 0 && sl >= 0) ? s + cols.W + std::size_t(sl) * kAction
                                         : cols.W_const + std::size_t(j) * kAction;
  }
  action_mean_cols(x, ws, ws.ytilde.data());
  const double* yt = ws.ytilde.data();
  switch (dr.rule) {
    case Rule::explore:
      for (int i = 0; i < kAction; ++i) ws.g[i] = (dr.y[i] - yt[i]) * yt[i] * (1.0 - yt[i]);
      break;
    case Rule::replay_absolute:
      action_replay_cols(dr.tag, x, ws, ws.yrep.data());
      for (int i = 0; i < kAction; ++i) ws.g[i] = ws.yrep[i] * yt[i] * (1.0 - yt[i]);
      break;
    case Rule::replay_difference:
      action_replay_cols(dr.tag, x, ws, ws.yrep.data());
      for (int i = 0; i < kAction; ++i) ws.g[i] = (ws.yrep[i] - yt[i]) * yt[i] * (1.0 - yt[i]);
      break;
  }
}

// de_ij/dt = -e_ij/tau_e + g_i x_j over the slots.
void Network::eligibility_rhs(const double* s, double* out, Workspace& ws, const ColumnMap& cols) const {
  const double* e = s + cols.e;
  double* de = out + cols.e;
  const double* x = ws.x.data();
  const double inv_tau_e = 1.0 / p_.tau_e;
  const std::size_t n = std::size_t(cols.n) * kAction;
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) de[k] = -e[k] * inv_tau_e;
  for (int a = 0; a < ws.n_active; ++a) {
    const int j = ws.active[a];
    const int sl = cols.slot_of(j);
    if (sl < 0) continue;  // not represented (see rhs)
    const double xj = x[j];
    double* dej = de + std::size_t(sl) * kAction;
#pragma omp simd
    for (int i = 0; i < kAction; ++i) dej[i] += ws.g[i] * xj;
  }
}

// dW/dt = eta/sigma^2 R e, projected onto {w >= 0, |w_:j| fixed} (l2_clip), which is the dt -> 0
// limit of the published clip-and-normalise after every update; l1_initial: unconstrained.
void Network::weights_rhs(const double* s, double* out, const Drive& dr, const ColumnMap& cols) const {
  const Params& p = p_;
  const double* e = s + cols.e;
  const double* W = s + cols.W;
  double* dW = out + cols.W;
  const std::size_t n = std::size_t(cols.n) * kAction;
  const double k = p.eta / (p.sigma * p.sigma) * dr.reward;
  if (k == 0.0) {
    std::fill(dW, dW + n, 0.0);
    return;
  }
  if (p.weight_norm == WeightNorm::l1_initial) {
#pragma omp simd
    for (std::size_t m = 0; m < n; ++m) dW[m] = k * e[m];
    return;
  }
  for (int sl = 0; sl < cols.n; ++sl) {
    const double* w = W + std::size_t(sl) * kAction;
    const double* ej = e + std::size_t(sl) * kAction;
    double* dw = dW + std::size_t(sl) * kAction;
    const unsigned char* held = dr.w_clipped ? dr.w_clipped + std::size_t(cols.cell_of(sl)) * kAction : nullptr;
    if (held) {
#pragma omp simd
      for (int i = 0; i < kAction; ++i) {  // clipped at 0 (an event) until pushed up
        const double v = k * ej[i];
        dw[i] = (held[i] && v <= 0.0) ? 0.0 : v;
      }
    } else {
#pragma omp simd
      for (int i = 0; i < kAction; ++i) {
        const double v = k * ej[i];
        dw[i] = (w[i] <= 0.0 && v < 0.0) ? 0.0 : v;  // active constraint w >= 0
      }
    }
    // w.dw and w.w in one pass, each in the fixed eight-lane order of fixed_sum.
    static_assert(kAction % 8 == 0, "no tail");
    double sv[8] = {}, sw[8] = {};
    for (int b = 0; b < kAction / 8; ++b)
#pragma omp simd
      for (int l = 0; l < 8; ++l) {
        sv[l] += w[b * 8 + l] * dw[b * 8 + l];
        sw[l] += w[b * 8 + l] * w[b * 8 + l];
      }
    const double wv = ((sv[0] + sv[1]) + (sv[2] + sv[3])) + ((sv[4] + sv[5]) + (sv[6] + sv[7]));
    const double ww = ((sw[0] + sw[1]) + (sw[2] + sw[3])) + ((sw[4] + sw[5]) + (sw[6] + sw[7]));
    double c = ww > 0.0 ? wv / ww : 0.0;
    if (!(ww >= DBL_MIN && ww <= DBL_MAX) || !std::isfinite(wv)) {
      // Squares that overflow or underflow (a weights file of 1e200s): the same projection on w / max|w|.
      const double m = *std::max_element(w, w + kAction);  // w >= 0 under l2_clip
      if (m > 0.0 && std::isfinite(m)) {
        const double inv = 1.0 / m;
        const double sv2 = common::fixed_sum(kAction, [&](int i) { return (w[i] * inv) * dw[i]; });
        const double sw2 = common::fixed_sum(kAction, [&](int i) { return (w[i] * inv) * (w[i] * inv); });
        c = sw2 > 0.0 ? sv2 / sw2 * inv : 0.0;
      }
    }
    if (ww > 0.0 || c != 0.0) {
#pragma omp simd
      for (int i = 0; i < kAction; ++i) dw[i] -= c * w[i];
    }
  }
}

void Network::jacobian_diagonal(const double* s, const Drive& dr, Workspace& ws, double* diag) const {
  jacobian_diagonal(s, dr, ws, full_columns(), diag);
}

void Network::jacobian_diagonal(const double* s, const Drive& dr, Workspace& ws, const ColumnMap& cols,
                                double* diag) const {
  // The dominant diagonal terms: linear decays and the rate-dependent STP terms. The recurrent
  // self-coupling is zero (no self-connections) and the weight block has no diagonal decay.
  const Params& p = p_;
  const std::size_t n = std::size_t(cols.W >= 0 ? cols.W : cols.e) + std::size_t(cols.n) * kAction;
  std::fill(diag, diag + n, 0.0);
  if (dr.frozen) return;
  rate(s + L_.I, ws.x.data());
  if (cols.D >= 0) {
    for (int j = 0; j < kPlace; ++j) diag[L_.I + j] = -1.0 / p.tau_I;
    if (cols.inh >= 0) diag[cols.inh] = -1.0 / p.tau_inh;
    for (int sl = 0; sl < cols.n; ++sl) {
      const double xk = ws.x[std::size_t(cols.cell_of(sl))];
      diag[cols.D + sl] = -1.0 / p.tau_D - xk * s[cols.F + sl];
      diag[cols.F + sl] = -1.0 / p.tau_F - p.U * xk;
      diag[cols.psi + sl] = -1.0 / p.tau_psi;
    }
    std::fill(diag + cols.e, diag + cols.e + std::size_t(cols.n) * kAction, -1.0 / p.tau_e);
    return;
  }
  const double* F = s + L_.F;
  for (int j = 0; j < kPlace; ++j) {
    diag[L_.I + j] = -1.0 / p.tau_I;
    diag[L_.D + j] = -1.0 / p.tau_D - ws.x[j] * F[j];
    diag[L_.F + j] = -1.0 / p.tau_F - p.U * ws.x[j];
    diag[L_.psi + j] = -1.0 / p.tau_psi;
  }
  if (L_.inh >= 0) diag[L_.inh] = -1.0 / p.tau_inh;
  std::fill(diag + cols.e, diag + cols.e + std::size_t(cols.n) * kAction, -1.0 / p.tau_e);
}

}  // namespace revreplay::model
