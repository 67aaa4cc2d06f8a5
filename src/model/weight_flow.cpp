#include "model/weight_flow.hpp"

#include <cmath>

#include "common/reduce.hpp"
#include "model/params.hpp"

namespace revreplay::model {

int flow_column_l2(int kAction, double* w, const double* v, double A) {
  double u[kMaxAction], n[kMaxAction];
  bool held[kMaxAction];
  for (int i = 0; i < kAction; ++i) {
    held[i] = w[i] <= 0.0 && v[i] <= 0.0;
    if (w[i] < 0.0) w[i] = 0.0;  // off the feasible set (round-off): project
  }
  int clips = 0;
  for (int iter = 0; iter <= kAction && A > 0.0; ++iter) {
    for (int i = 0; i < kAction; ++i) u[i] = held[i] ? 0.0 : v[i];
    const double a2 = common::fixed_sum(kAction, [&](int i) { return u[i] * u[i]; });
    if (!(a2 > 0.0)) return clips;  // no push (or one too small to square: no flow either)
    const double a = std::sqrt(a2);
    // The column's norm, safe from overflow (a weights file of 1e200s; bit-identical otherwise).
    const double r = common::safe_norm(kAction, [&](int i) { return w[i]; });
    if (!(r > 0.0)) return clips;
    for (int i = 0; i < kAction; ++i) u[i] /= a;
    const double c = common::fixed_sum(kAction, [&](int i) { return w[i] * u[i]; }) / r;
    for (int i = 0; i < kAction; ++i) n[i] = w[i] / r - c * u[i];
    const double s = std::sqrt(common::fixed_sum(kAction, [&](int i) { return n[i] * n[i]; }));
    if (!(s > 1e-15)) return clips;  // w on the axis of the push: a fixed point
    for (int i = 0; i < kAction; ++i) n[i] /= s;
    const double phi0 = std::atan2(s, c);  // in (0, pi)
    const double lt0 = std::log(std::tan(0.5 * phi0));
    const double lt_end = lt0 - a * A / r;  // log tan(phi/2) decreases linearly in A
    // The first free weight to reach 0: the component's zero on the circle nearest phi0.
    int best = -1;
    double bphi = 0.0;
    for (int i = 0; i < kAction; ++i) {
      if (held[i] || !(u[i] < 0.0) || !(w[i] > 0.0)) continue;
      const double phi_i = std::atan2(-u[i], n[i]);
      if (phi_i > bphi) {
        bphi = phi_i;
        best = i;
      }
    }
    const double lt_clip = best >= 0 ? std::log(std::tan(0.5 * bphi)) : -INFINITY;
    const bool clip = best >= 0 && lt_clip > lt_end;
    const double phi = clip ? std::min(bphi, phi0) : 2.0 * std::atan(std::exp(lt_end));
    const double cp = r * std::cos(phi), sp = r * std::sin(phi);
    for (int i = 0; i < kAction; ++i) w[i] = held[i] ? 0.0 : cp * u[i] + sp * n[i];
    // Weights at or below 0 with a downward push are clipped (the chosen one, and any that
    // reach 0 within round-off of it).
    for (int i = 0; i < kAction; ++i) {
      if (!held[i] && (i == best && clip ? true : (w[i] <= 0.0 && u[i] < 0.0))) {
        w[i] = 0.0;
        held[i] = true;
        ++clips;
      } else if (w[i] < 0.0) {
        w[i] = 0.0;
      }
    }
    if (!clip) return clips;
    A -= std::max(0.0, (lt0 - lt_clip) * r / a);
  }
  return clips;
}

void flow_column_l1(int kAction, double* w, const double* v, double A) {
#pragma omp simd
  for (int i = 0; i < kAction; ++i) w[i] += A * v[i];
}

}  // namespace revreplay::model
