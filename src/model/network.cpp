#include "model/network.hpp"

#include "common/errors.hpp"
#include "common/reduce.hpp"
#include "common/vmath.hpp"

#include <algorithm>
#include <cfloat>
#include <cmath>
#include <numbers>

namespace revreplay::model {

namespace {
constexpr double kPi = std::numbers::pi;
// The published size: kernels over the action cells are compiled for it with a constant trip
// count (the fast path), and for any other count with a run-time one; same operations, same order.
constexpr int kA72 = kDefaultAction;

int checked_grid(const Params& p) {
  const long syn = long(p.grid_n) * p.grid_n * p.action_count;
  if (p.grid_n < 2 || p.grid_n > kMaxGrid || p.action_count < 4 || p.action_count > kMaxAction || syn > kMaxSynapses)
    throw InputError("network size place.grid_n = " + std::to_string(p.grid_n) + ", action.count = " +
                     std::to_string(p.action_count) + " is not supported: place.grid_n in [2, " + std::to_string(kMaxGrid) +
                     "], action.count in [4, " + std::to_string(kMaxAction) + "], place.grid_n^2 x action.count <= " +
                     std::to_string(kMaxSynapses));
  return p.grid_n;
}

}  // namespace

Network::Network(const Params& p)
    : p_(p), ng_(checked_grid(p)), np_(ng_ * ng_), na_(p.action_count),
      cx_(std::size_t(ng_)), cy_(std::size_t(ng_)), angle_(std::size_t(na_)), cos_(std::size_t(na_)),
      sin_(std::size_t(na_)), nn_(std::size_t(np_)), nb_(std::size_t(np_)), nw_(std::size_t(np_)) {
  const int syn = np_ * na_;
  L_.I = 0;
  L_.D = np_;
  L_.F = 2 * np_;
  L_.psi = 3 * np_;
  L_.head = 4 * np_;
  if (p_.inhibition) {
    L_.inh = 4 * np_;
    L_.head = 4 * np_ + 1;
  }
  L_.e = L_.head;
  L_.W = L_.head + syn;
  L_.size = L_.head + 2 * syn;
  // The place-field geometry follows the arena and the grid (model::geometry_scale; 1 by default).
  spacing_ = effective_spacing(p_);
  width_ = effective_field_width(p_);
  const double mid = 0.5 * (ng_ - 1);  // 4.5 for the 10 x 10 grid
  for (int c = 0; c < ng_; ++c) cx_[std::size_t(c)] = (c - mid) * spacing_;  // col 0 west
  for (int r = 0; r < ng_; ++r) cy_[std::size_t(r)] = (mid - r) * spacing_;  // row 0 north
  const double step_deg = 360.0 / na_;  // 5 for 72 cells
  for (int i = 0; i < na_; ++i) {
    angle_[std::size_t(i)] = i * (step_deg * kPi / 180.0);
    cos_[std::size_t(i)] = std::cos(angle_[std::size_t(i)]);
    sin_[std::size_t(i)] = std::sin(angle_[std::size_t(i)]);
  }
  // Eight-neighbour stencil, ascending index (the order of a dense row product).
  const int kGrid = ng_;
  for (int j = 0; j < np_; ++j) {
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
#define RR_INLINE inline __attribute__((always_inline))
// The published grid side and cell count: the fast paths' compile-time trip counts.
constexpr int kG10 = kDefaultGrid, kN100 = kDefaultGrid * kDefaultGrid;

template <int NG>
RR_INLINE void place_input_body(int ng, double px, double py, double k, double amp, const double* cx, const double* cy,
                                double* out) {
  const int n = NG > 0 ? NG : ng;
  double ex[NG > 0 ? NG : kMaxGrid], ey[NG > 0 ? NG : kMaxGrid];
#pragma omp simd
  for (int c = 0; c < n; ++c) {
    const double d = px - cx[c];
    ex[c] = common::vexp(-d * d * k);
  }
#pragma omp simd
  for (int r = 0; r < n; ++r) {
    const double d = py - cy[r];
    ey[r] = amp * common::vexp(-d * d * k);
  }
  for (int r = 0; r < n; ++r)
#pragma omp simd
    for (int c = 0; c < n; ++c) out[r * n + c] = ey[r] * ex[c];
}
REVREPLAY_HOT void place_input_kernel(int n, double px, double py, double k, double amp, const double* cx, const double* cy,
                                      double* out) {
  if (n == kG10) place_input_body<kG10>(n, px, py, k, amp, cx, cy, out);
  else place_input_body<0>(n, px, py, k, amp, cx, cy, out);
}

template <int NP>
RR_INLINE void rate_body(int np, double alpha, double eps, double top, const double* I, double* x) {
  const int n = NP > 0 ? NP : np;
#pragma omp simd
  for (int j = 0; j < n; ++j) x[j] = std::clamp(alpha * (I[j] - eps), 0.0, top);
}

template <int NP>
RR_INLINE int collect_body(int np, const double* x, int* active) {
  const int N = NP > 0 ? NP : np;
  int n = 0;
  for (int j = 0; j < N; ++j)
    if (x[j] > 0.0) active[n++] = j;
  return n;
}
}  // namespace

int Network::nearest_cell(double x, double y) const {
  // The nearest centres change at the multiples of the spacing (centres at (c - (n-1)/2) spacing).
  const int col = std::clamp(int(std::floor(x / spacing_ + 0.5 * ng_)), 0, ng_ - 1);
  const int row = std::clamp(int(std::floor(0.5 * ng_ - y / spacing_)), 0, ng_ - 1);
  return row * ng_ + col;
}

void Network::place_input(double px, double py, double* out) const {
  place_input_kernel(ng_, px, py, 1.0 / (2.0 * width_ * width_), p_.I_place_max, cx_.data(), cy_.data(), out);
}

namespace {
// The kernels over the action cells: KA = the count known at compile time (72, the fast path),
// or 0 (the count na at run time). Inlined into the REVREPLAY_HOT callers, which dispatch once.
template <int KA>
RR_INLINE int count(int na) {
  return KA > 0 ? KA : na;
}

template <int KA>
RR_INLINE void heading_code_body(int na, double th, double inv, const double* angle, double* out) {
  const int A = count<KA>(na);
#pragma omp simd
  for (int i = 0; i < A; ++i) {
    double d = th - angle[i];  // in (-2pi, 2pi): wrap to (-pi, pi]
    d = d > kPi ? d - 2 * kPi : d;
    d = d <= -kPi ? d + 2 * kPi : d;
    out[i] = common::vexp(-d * d * inv);
  }
}
// (A file-local kernel: GCC 12 cannot call target_clones member functions from other files.)
REVREPLAY_HOT void heading_code_kernel(int na, double th, double inv, const double* angle, double* out) {
  if (na == kA72) heading_code_body<kA72>(na, th, inv, angle, out);
  else heading_code_body<0>(na, th, inv, angle, out);
}

template <int KA>
RR_INLINE void mean_body(int na, bool clip, double c1, double off, const double* x, const int* active,
                         const double* const* wcol, int n_active, double* scratch, double* ytilde) {
  const int A = count<KA>(na);
  double local[KA > 0 ? KA : 1];
  double* acc = KA > 0 ? local : scratch;
  for (int i = 0; i < A; ++i) acc[i] = 0.0;
  // Four columns per pass over acc (the passes are store-bound); each element still adds the
  // columns one at a time in their order, so the sums are the same.
  int a = 0;
  for (; a + 4 <= n_active; a += 4) {
    const double x0 = x[active[a]], x1 = x[active[a + 1]], x2 = x[active[a + 2]], x3 = x[active[a + 3]];
    const double *w0 = wcol[a], *w1 = wcol[a + 1], *w2 = wcol[a + 2], *w3 = wcol[a + 3];
    if (clip) {
#pragma omp simd
      for (int i = 0; i < A; ++i)
        acc[i] = (((acc[i] + std::max(w0[i], 0.0) * x0) + std::max(w1[i], 0.0) * x1) + std::max(w2[i], 0.0) * x2) +
                 std::max(w3[i], 0.0) * x3;
    } else {
#pragma omp simd
      for (int i = 0; i < A; ++i) acc[i] = (((acc[i] + w0[i] * x0) + w1[i] * x1) + w2[i] * x2) + w3[i] * x3;
    }
  }
  for (; a < n_active; ++a) {
    const double xj = x[active[a]];
    const double* w = wcol[a];
    if (clip) {
#pragma omp simd
      for (int i = 0; i < A; ++i) acc[i] += std::max(w[i], 0.0) * xj;
    } else {
#pragma omp simd
      for (int i = 0; i < A; ++i) acc[i] += w[i] * xj;
    }
  }
#pragma omp simd
  for (int i = 0; i < A; ++i) ytilde[i] = common::vlogistic(c1 * acc[i] + off);
}

template <int KA>
RR_INLINE void replay_body(int na, bool clip, double c1, double off, const double* T, const double* x,
                           const int* active, const double* const* wcol, int n_active, double* scratch, double* yrep) {
  const int A = count<KA>(na);
  double local[KA > 0 ? KA : 1];
  double* acc = KA > 0 ? local : scratch;
  for (int i = 0; i < A; ++i) acc[i] = 0.0;
  int a = 0;  // two columns per pass, in order (as mean_body)
  for (; a + 2 <= n_active; a += 2) {
    const int j0 = active[a], j1 = active[a + 1];
    const double x0 = x[j0], x1 = x[j1];
    const double *w0 = wcol[a], *w1 = wcol[a + 1];
    const double *t0 = T + std::size_t(j0) * A, *t1 = T + std::size_t(j1) * A;
    if (clip) {
#pragma omp simd
      for (int i = 0; i < A; ++i)
        acc[i] = (acc[i] + (std::max(w0[i], 0.0) + t0[i]) * x0) + (std::max(w1[i], 0.0) + t1[i]) * x1;
    } else {
#pragma omp simd
      for (int i = 0; i < A; ++i) acc[i] = (acc[i] + (w0[i] + t0[i]) * x0) + (w1[i] + t1[i]) * x1;
    }
  }
  for (; a < n_active; ++a) {
    const int j = active[a];
    const double xj = x[j];
    const double* w = wcol[a];
    const double* t = T + std::size_t(j) * A;
    if (clip) {
#pragma omp simd
      for (int i = 0; i < A; ++i) acc[i] += (std::max(w[i], 0.0) + t[i]) * xj;
    } else {
#pragma omp simd
      for (int i = 0; i < A; ++i) acc[i] += (w[i] + t[i]) * xj;
    }
  }
#pragma omp simd
  for (int i = 0; i < A; ++i) yrep[i] = common::vlogistic(c1 * acc[i] + off);
}

// de = -e/tau_e over the slots, then g x_j into the columns of the active slotted cells.
template <int KA>
RR_INLINE void eligibility_body(int na, const double* e, double* de, const ColumnMap& cols, double inv_tau_e,
                                const double* x, const int* active, int n_active, const double* g) {
  const int A = count<KA>(na);
  const std::size_t n = std::size_t(cols.n) * A;
#pragma omp simd
  for (std::size_t k = 0; k < n; ++k) de[k] = -e[k] * inv_tau_e;
  for (int a = 0; a < n_active; ++a) {
    const int j = active[a];
    const int sl = cols.slot_of(j);
    if (sl < 0) continue;  // not represented (see rhs)
    const double xj = x[j];
    double* dej = de + std::size_t(sl) * A;
#pragma omp simd
    for (int i = 0; i < A; ++i) dej[i] += g[i] * xj;
  }
}

// One column of the projected weight flow (Network::weights_rhs).
template <int KA>
RR_INLINE void weight_column_body(int na, double k, const double* w, const double* ej, const unsigned char* held,
                                  double* dw) {
  const int A = count<KA>(na);
  if (held) {
#pragma omp simd
    for (int i = 0; i < A; ++i) {  // clipped at 0 (an event) until pushed up
      const double v = k * ej[i];
      dw[i] = (held[i] && v <= 0.0) ? 0.0 : v;
    }
  } else {
#pragma omp simd
    for (int i = 0; i < A; ++i) {
      const double v = k * ej[i];
      dw[i] = (w[i] <= 0.0 && v < 0.0) ? 0.0 : v;  // active constraint w >= 0
    }
  }
  // w.dw and w.w in one pass, each in the fixed eight-lane order of fixed_sum (the tail of a
  // count that is not a multiple of 8 added last, as fixed_sum does).
  double sv[8] = {}, sw[8] = {};
  const int blocks = A / 8;
  for (int b = 0; b < blocks; ++b)
#pragma omp simd
    for (int l = 0; l < 8; ++l) {
      sv[l] += w[b * 8 + l] * dw[b * 8 + l];
      sw[l] += w[b * 8 + l] * w[b * 8 + l];
    }
  double wv = ((sv[0] + sv[1]) + (sv[2] + sv[3])) + ((sv[4] + sv[5]) + (sv[6] + sv[7]));
  double ww = ((sw[0] + sw[1]) + (sw[2] + sw[3])) + ((sw[4] + sw[5]) + (sw[6] + sw[7]));
  if (A % 8 != 0) {
    double tv = 0, tw = 0;
    for (int i = blocks * 8; i < A; ++i) {
      tv += w[i] * dw[i];
      tw += w[i] * w[i];
    }
    wv += tv;
    ww += tw;
  }
  double c = ww > 0.0 ? wv / ww : 0.0;
  if (!(ww >= DBL_MIN && ww <= DBL_MAX) || !std::isfinite(wv)) {
    // Squares that overflow or underflow (a weights file of 1e200s): the same projection on w / max|w|.
    const double m = *std::max_element(w, w + A);  // w >= 0 under l2_clip
    if (m > 0.0 && std::isfinite(m)) {
      const double inv = 1.0 / m;
      const double sv2 = common::fixed_sum(A, [&](int i) { return (w[i] * inv) * dw[i]; });
      const double sw2 = common::fixed_sum(A, [&](int i) { return (w[i] * inv) * (w[i] * inv); });
      c = sw2 > 0.0 ? sv2 / sw2 * inv : 0.0;
    }
  }
  if (ww > 0.0 || c != 0.0) {
#pragma omp simd
    for (int i = 0; i < A; ++i) dw[i] -= c * w[i];
  }
}
}  // namespace

void Network::heading_code(double theta, double* out) const {
  double th = std::fmod(theta, 2 * kPi);
  if (th < 0) th += 2 * kPi;
  heading_code_kernel(na_, th, 1.0 / code_den_, angle_.data(), out);
}

void Network::rate(const double* I, double* x) const {
  if (np_ == kN100) rate_body<kN100>(np_, p_.alpha, p_.epsilon, p_.rate_max, I, x);
  else rate_body<0>(np_, p_.alpha, p_.epsilon, p_.rate_max, I, x);
}

double Network::sigmoid_arg(double wx) const {
  return p_.sigmoid == Sigmoid::midpoint ? p_.c1 * (wx - p_.c2) : p_.c1 * wx + p_.c2;
}


int Network::collect_active(const double* x, Workspace& ws) const {
  ws.n_active = np_ == kN100 ? collect_body<kN100>(np_, x, ws.active.data()) : collect_body<0>(np_, x, ws.active.data());
  return ws.n_active;
}

void Network::action_mean(const double* W, const double* x, Workspace& ws, double* ytilde) const {
  for (int a = 0; a < ws.n_active; ++a) ws.wcol[std::size_t(a)] = W + std::size_t(ws.active[std::size_t(a)]) * na_;
  action_mean_cols(x, ws, ytilde);
}

void Network::action_replay(const double* W, const double* T, const double* x, Workspace& ws,
                            double* yrep) const {
  for (int a = 0; a < ws.n_active; ++a) ws.wcol[std::size_t(a)] = W + std::size_t(ws.active[std::size_t(a)]) * na_;
  action_replay_cols(T, x, ws, yrep);
}

void Network::action_mean_cols(const double* x, Workspace& ws, double* ytilde) const {
  const bool clip = p_.weight_norm == WeightNorm::l2_clip;
  const double c1 = p_.c1, off = p_.sigmoid == Sigmoid::midpoint ? -p_.c1 * p_.c2 : p_.c2;
  if (na_ == kA72)
    mean_body<kA72>(na_, clip, c1, off, x, ws.active.data(), ws.wcol.data(), ws.n_active, ws.acc.data(), ytilde);
  else
    mean_body<0>(na_, clip, c1, off, x, ws.active.data(), ws.wcol.data(), ws.n_active, ws.acc.data(), ytilde);
}

void Network::action_replay_cols(const double* T, const double* x, Workspace& ws, double* yrep) const {
  const bool clip = p_.weight_norm == WeightNorm::l2_clip;
  const double c1 = p_.c1, off = p_.sigmoid == Sigmoid::midpoint ? -p_.c1 * p_.c2 : p_.c2;
  if (na_ == kA72)
    replay_body<kA72>(na_, clip, c1, off, T, x, ws.active.data(), ws.wcol.data(), ws.n_active, ws.acc.data(), yrep);
  else
    replay_body<0>(na_, clip, c1, off, T, x, ws.active.data(), ws.wcol.data(), ws.n_active, ws.acc.data(), yrep);
}

void Network::population_vector(const double* y, double& angle, double& magnitude) const {
  double s = 0, c = 0;
  for (int i = 0; i < na_; ++i) {
    s += y[i] * sin_[std::size_t(i)];
    c += y[i] * cos_[std::size_t(i)];
  }
  angle = std::atan2(s, c);
  if (angle < 0) angle += 2 * kPi;
  magnitude = std::sqrt(s * s + c * c);
}

void Network::initial_state(double* s, const double* W0) const {
  std::fill(s, s + L_.size, 0.0);
  for (int j = 0; j < np_; ++j) {
    s[L_.I + j] = 0.0;
    s[L_.D + j] = 1.0;
    s[L_.F + j] = p_.U;
    s[L_.psi + j] = p_.psi_ss;
  }
  std::copy(W0, W0 + n_syn(), s + L_.W);
}

void Network::clamp_bounds(double* s) const {
  for (int k = 0; k < np_; ++k) {
    s[L_.psi + k] = std::min(s[L_.psi + k], p_.psi_max);
    s[L_.D + k] = std::clamp(s[L_.D + k], 0.0, 1.0);
    s[L_.F + k] = std::clamp(s[L_.F + k], 0.0, 1.0);
  }
}

void Network::normalise_weights(double* W, bool initial) const {
  const int kAction = na_;
  for (int j = 0; j < np_; ++j) {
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
  c.n = np_;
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
    std::fill(out, out + cols.e + std::size_t(cols.n) * na_, 0.0);
  } else {
    if (cols.D >= 0) compact_place_rhs(s, out, dr, ws, cols);
    else place_cells_rhs(s, out, dr, ws);
    action_factor(s, dr, ws, cols);
    eligibility_rhs(s, out, ws, cols);
  }
  if (cols.W >= 0) weights_rhs(s, out, dr, cols);
}

// tau_I dI/dt, dD/dt, dF/dt, dpsi/dt (and the inhibition) for all N cells; leaves the rates in ws.x.
void Network::place_cells_rhs(const double* s, double* out, const Drive& dr, Workspace& ws) const {
  const Params& p = p_;
  const int kPlace = np_;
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
  double* xdf = ws.xdf.data();
  double* syn = ws.syn.data();
  for (int k = 0; k < kPlace; ++k) xdf[k] = x[k] * D[k] * F[k];
  if (dr.lambda != 0.0) {
    for (int j = 0; j < kPlace; ++j) {
      double acc = 0;
      const int nn = nn_[std::size_t(j)];
      const auto& nb = nb_[std::size_t(j)];
      const auto& nw = nw_[std::size_t(j)];
      for (int m = 0; m < nn; ++m) acc += nw[std::size_t(m)] * xdf[nb[std::size_t(m)]];
      syn[j] = dr.lambda * acc;
    }
  } else {
    std::fill(syn, syn + kPlace, 0.0);
  }
  const double inh = L_.inh >= 0 ? s[L_.inh] : 0.0;
  const double inv_tau_I = 1.0 / p.tau_I;
  for (int j = 0; j < kPlace; ++j)
    dI[j] = (-I[j] + std::min(psi[j], p.psi_max) * syn[j] + dr.place_input[j] - inh) * inv_tau_I;
  if (L_.inh >= 0) {
    double sx = 0;
    for (int k = 0; k < kPlace; ++k) sx += x[k];
    out[L_.inh] = (-inh + p.w_inh * sx) / p.tau_inh;
  }
#pragma omp simd
  for (int k = 0; k < kPlace; ++k) {
    dD[k] = (1.0 - D[k]) / p.tau_D - xdf[k];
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
  const int kPlace = np_;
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
  const int kAction = na_;
  const double* x = ws.x.data();
  collect_active(x, ws);
  for (int a = 0; a < ws.n_active; ++a) {
    const int j = ws.active[std::size_t(a)];
    const int sl = cols.slot_of(j);
    ws.wcol[std::size_t(a)] = (cols.W >= 0 && sl >= 0) ? s + cols.W + std::size_t(sl) * kAction
                                                       : cols.W_const + std::size_t(j) * kAction;
  }
  action_mean_cols(x, ws, ws.ytilde.data());
  const double* yt = ws.ytilde.data();
  double* g = ws.g.data();
  switch (dr.rule) {
    case Rule::explore:
      for (int i = 0; i < kAction; ++i) g[i] = (dr.y[i] - yt[i]) * yt[i] * (1.0 - yt[i]);
      break;
    case Rule::replay_absolute:
      action_replay_cols(dr.tag, x, ws, ws.yrep.data());
      for (int i = 0; i < kAction; ++i) g[i] = ws.yrep[std::size_t(i)] * yt[i] * (1.0 - yt[i]);
      break;
    case Rule::replay_difference:
      action_replay_cols(dr.tag, x, ws, ws.yrep.data());
      for (int i = 0; i < kAction; ++i) g[i] = (ws.yrep[std::size_t(i)] - yt[i]) * yt[i] * (1.0 - yt[i]);
      break;
  }
}

// de_ij/dt = -e_ij/tau_e + g_i x_j over the slots.
void Network::eligibility_rhs(const double* s, double* out, Workspace& ws, const ColumnMap& cols) const {
  const double inv_tau_e = 1.0 / p_.tau_e;
  if (na_ == kA72)
    eligibility_body<kA72>(na_, s + cols.e, out + cols.e, cols, inv_tau_e, ws.x.data(), ws.active.data(), ws.n_active,
                           ws.g.data());
  else
    eligibility_body<0>(na_, s + cols.e, out + cols.e, cols, inv_tau_e, ws.x.data(), ws.active.data(), ws.n_active,
                        ws.g.data());
}

// dW/dt = eta/sigma^2 R e, projected onto {w >= 0, |w_:j| fixed} (l2_clip), which is the dt -> 0
// limit of the published clip-and-normalise after every update; l1_initial: unconstrained.
void Network::weights_rhs(const double* s, double* out, const Drive& dr, const ColumnMap& cols) const {
  const Params& p = p_;
  const int kAction = na_;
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
    if (na_ == kA72) weight_column_body<kA72>(na_, k, w, ej, held, dw);
    else weight_column_body<0>(na_, k, w, ej, held, dw);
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
  const int kPlace = np_;
  const std::size_t n = std::size_t(cols.W >= 0 ? cols.W : cols.e) + std::size_t(cols.n) * na_;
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
    std::fill(diag + cols.e, diag + cols.e + std::size_t(cols.n) * na_, -1.0 / p.tau_e);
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
  std::fill(diag + cols.e, diag + cols.e + std::size_t(cols.n) * na_, -1.0 / p.tau_e);
}

}  // namespace revreplay::model
