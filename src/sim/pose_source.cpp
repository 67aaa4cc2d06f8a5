#include "sim/pose_source.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "body/arena.hpp"

namespace revreplay::sim {

HermitePath HermitePath::from_samples(const std::vector<double>& t, const std::vector<double>& x,
                                      const std::vector<double>& y, const std::vector<double>& theta,
                                      const std::vector<std::size_t>& jumps) {
  HermitePath h;
  const std::size_t n = t.size();
  std::vector<double> th(n);
  for (std::size_t k = 0; k < n; ++k)
    th[k] = k == 0 ? theta[0] : th[k - 1] + body::wrap_pi(theta[k] - theta[k - 1]);
  h.knots_.reserve(n + jumps.size());
  std::size_t lo = 0;  // first sample of the current piece
  for (std::size_t p = 0; p <= jumps.size(); ++p) {
    const std::size_t hi = p < jumps.size() ? jumps[p] : n;  // one past its last sample
    auto deriv = [&](const std::vector<double>& v, std::size_t k) {
      if (hi - lo < 2) return 0.0;
      if (k == lo) return (v[lo + 1] - v[lo]) / (t[lo + 1] - t[lo]);
      if (k == hi - 1) return (v[hi - 1] - v[hi - 2]) / (t[hi - 1] - t[hi - 2]);
      const double h0 = t[k] - t[k - 1], h1 = t[k + 1] - t[k];
      // Derivative of the parabola through three points.
      return (-h1 / (h0 * (h0 + h1))) * v[k - 1] + ((h1 - h0) / (h0 * h1)) * v[k] + (h0 / (h1 * (h0 + h1))) * v[k + 1];
    };
    for (std::size_t k = lo; k < hi; ++k)
      h.knots_.push_back({t[k], x[k], y[k], th[k], deriv(x, k), deriv(y, k), deriv(th, k)});
    if (hi < n) {  // continue the last motion up to the jump
      const Knot e = h.knots_.back();
      const double dt = t[hi] - e.t;
      h.knots_.push_back({t[hi], e.x + e.dx * dt, e.y + e.dy * dt, e.theta + e.dtheta * dt, e.dx, e.dy, e.dtheta});
    }
    lo = hi;
  }
  return h;
}

std::vector<std::size_t> find_pose_jumps(const std::vector<double>& t, const std::vector<double>& x,
                                         const std::vector<double>& y, const std::vector<double>& theta,
                                         double max_speed, double max_turn) {
  std::vector<std::size_t> out;
  for (std::size_t k = 1; k < t.size(); ++k) {
    const double dt = t[k] - t[k - 1];
    const double d = std::hypot(x[k] - x[k - 1], y[k] - y[k - 1]);
    const double dth = std::fabs(body::wrap_pi(theta[k] - theta[k - 1]));
    if (d > 2.0 * max_speed * dt + 1e-9 || dth > 2.0 * max_turn * dt + 1e-9) out.push_back(k);
  }
  return out;
}

void HermitePath::push(const Knot& k) {
  // A knot at the time of the last one replaces it.
  if (!knots_.empty() && k.t <= knots_.back().t + 1e-12) knots_.pop_back();
  Knot kk = k;
  if (!knots_.empty()) kk.theta = knots_.back().theta + body::wrap_pi(k.theta - knots_.back().theta);
  knots_.push_back(kk);
}

void HermitePath::truncate_from(double t) {
  while (knots_.size() > 1 && knots_.back().t >= t - 1e-12) knots_.pop_back();
  cursor_ = 0;
}

void HermitePath::trim_before(double t) {
  std::size_t keep = 0;
  while (keep + 1 < knots_.size() && knots_[keep + 1].t <= t) ++keep;
  if (keep > 0) {
    knots_.erase(knots_.begin(), knots_.begin() + std::ptrdiff_t(keep));
    cursor_ = 0;
  }
}

body::Pose HermitePath::pose_at(double t) const {
  const std::size_t n = knots_.size();
  if (n == 1 || t <= knots_.front().t) {
    const Knot& k = knots_.front();
    return {k.x, k.y, body::wrap_2pi(k.theta)};
  }
  if (t >= knots_.back().t) {
    const Knot& k = knots_.back();
    return {k.x, k.y, body::wrap_2pi(k.theta)};
  }
  // Monotone queries are the common case: walk from the cursor.
  std::size_t i = std::min(cursor_, n - 2);
  if (knots_[i].t > t) {
    i = std::size_t(std::upper_bound(knots_.begin(), knots_.end(), t, [](double v, const Knot& k) { return v < k.t; }) -
                    knots_.begin()) - 1;
  } else {
    while (i + 1 < n - 1 && knots_[i + 1].t <= t) ++i;
  }
  cursor_ = i;
  const Knot& a = knots_[i];
  const Knot& b = knots_[i + 1];
  const double h = b.t - a.t;
  const double s = (t - a.t) / h;
  const double s2 = s * s, s3 = s2 * s;
  const double h00 = 2 * s3 - 3 * s2 + 1, h10 = s3 - 2 * s2 + s, h01 = -2 * s3 + 3 * s2, h11 = s3 - s2;
  auto herm = [&](double p0, double m0, double p1, double m1) { return h00 * p0 + h10 * h * m0 + h01 * p1 + h11 * h * m1; };
  return {herm(a.x, a.dx, b.x, b.dx), herm(a.y, a.dy, b.y, b.dy), body::wrap_2pi(herm(a.theta, a.dtheta, b.theta, b.dtheta))};
}

}  // namespace revreplay::sim
