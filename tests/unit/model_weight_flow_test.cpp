// The closed-form weight flow of a silent column (model/weight_flow.hpp) against a fine
// numerical integration of the same projected flow, and its invariants.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "model/params.hpp"
#include "model/weight_flow.hpp"

constexpr int kAction = revreplay::model::kDefaultAction;  // the default network's action cells

namespace {

using Col = std::vector<double>;

// dw/dA = P_w(v): held components (w_i = 0 and v_i <= 0) stay; the free part of v is projected
// onto the tangent of the sphere. RK4 on the free set, with a component that would cross 0
// stopped there (the step is cut at the crossing by bisection on the step length), so the
// reference is accurate to the step's order everywhere but at the clip instants.
Col rhs(const Col& w, const Col& v, const std::vector<bool>& held) {
  Col d(kAction, 0.0);
  double wv = 0, ww = 0;
  for (int i = 0; i < kAction; ++i) {
    d[i] = held[i] ? 0.0 : v[i];
    wv += w[i] * d[i];
    ww += w[i] * w[i];
  }
  for (int i = 0; i < kAction; ++i) d[i] -= w[i] * wv / ww;
  for (int i = 0; i < kAction; ++i)
    if (held[i]) d[i] = 0.0;
  return d;
}

Col rk4(const Col& w, const Col& v, const std::vector<bool>& held, double h) {
  auto add = [](const Col& a, const Col& b, double c) {
    Col o(a);
    for (int i = 0; i < kAction; ++i) o[i] += c * b[i];
    return o;
  };
  const Col k1 = rhs(w, v, held), k2 = rhs(add(w, k1, h / 2), v, held), k3 = rhs(add(w, k2, h / 2), v, held),
            k4 = rhs(add(w, k3, h), v, held);
  Col o(w);
  for (int i = 0; i < kAction; ++i) o[i] += h / 6 * (k1[i] + 2 * k2[i] + 2 * k3[i] + k4[i]);
  return o;
}

Col integrate(Col w, const Col& v, double A, double h) {
  std::vector<bool> held(kAction);
  for (int i = 0; i < kAction; ++i) held[i] = w[i] <= 0 && v[i] <= 0;
  double a = 0;
  while (a < A - 1e-15) {
    double step = std::min(h, A - a);
    Col n = rk4(w, v, held, step);
    int first = -1;
    for (int i = 0; i < kAction; ++i)
      if (!held[i] && n[i] < 0) first = i;
    if (first >= 0) {  // cut the step at the first crossing
      double lo = 0, hi = step;
      for (int it = 0; it < 60; ++it) {
        const double mid = 0.5 * (lo + hi);
        const Col m = rk4(w, v, held, mid);
        bool any = false;
        for (int i = 0; i < kAction; ++i) any = any || (!held[i] && m[i] < 0);
        (any ? hi : lo) = mid;
      }
      step = hi;
      n = rk4(w, v, held, step);
      for (int i = 0; i < kAction; ++i)
        if (!held[i] && n[i] <= 0 && v[i] < 0) {
          n[i] = 0;
          held[i] = true;
        }
    }
    w = n;
    a += step;
  }
  return w;
}

double norm(const Col& w) {
  double s = 0;
  for (double x : w) s += x * x;
  return std::sqrt(s);
}

struct Case {
  Col w, v;
};

Case random_case(unsigned seed, double negative_fraction) {
  std::mt19937_64 g(seed);
  std::uniform_real_distribution<double> u(0, 1);
  Case c{Col(kAction), Col(kAction)};
  for (int i = 0; i < kAction; ++i) {
    c.w[i] = u(g) < 0.1 ? 0.0 : u(g);
    c.v[i] = (u(g) < negative_fraction ? -1.0 : 1.0) * u(g) * 3.0;
  }
  const double n = norm(c.w);
  for (double& x : c.w) x /= n;
  return c;
}

}  // namespace

TEST(WeightFlow, GreatCircleWithClipsMatchesFineIntegration) {
  int total_clips = 0;
  for (unsigned seed : {1u, 2u, 3u, 4u}) {
    for (double A : {0.01, 0.1, 0.5, 2.0}) {
      const Case c = random_case(seed, 0.6);
      Col closed = c.w;
      const int clips = revreplay::model::flow_column_l2(kAction, closed.data(), c.v.data(), A);
      total_clips += clips;
      const Col ref = integrate(c.w, c.v, A, 1e-3);
      double d = 0;
      for (int i = 0; i < kAction; ++i) d = std::max(d, std::fabs(closed[i] - ref[i]));
      EXPECT_LT(d, 1e-9) << "seed " << seed << " A " << A << " clips " << clips;
      EXPECT_NEAR(norm(closed), 1.0, 1e-12);
      for (int i = 0; i < kAction; ++i) {
        EXPECT_GE(closed[i], 0.0);
        if (c.w[i] == 0.0 && c.v[i] <= 0.0) {
          EXPECT_EQ(closed[i], 0.0);  // held stays held
        }
      }
    }
  }
  EXPECT_GT(total_clips, 40);  // the clip path is exercised
}

TEST(WeightFlow, ComposesOverSplitIntervals) {
  // The flow over A1 + A2 equals the flow over A1 then over A2 (the closed form restarts
  // cleanly from any point, clips included).
  const Case c = random_case(7, 0.7);
  Col once = c.w, twice = c.w;
  revreplay::model::flow_column_l2(kAction, once.data(), c.v.data(), 1.3);
  revreplay::model::flow_column_l2(kAction, twice.data(), c.v.data(), 0.4);
  revreplay::model::flow_column_l2(kAction, twice.data(), c.v.data(), 0.9);
  for (int i = 0; i < kAction; ++i) EXPECT_NEAR(once[i], twice[i], 1e-13) << i;
}

TEST(WeightFlow, ConvergesToTheNormalisedPositivePushAndHandlesDegenerateColumns) {
  Case c = random_case(11, 0.5);
  Col w = c.w;
  revreplay::model::flow_column_l2(kAction, w.data(), c.v.data(), 1e3);
  // Long flow: the direction of the free push, restricted to its positive part.
  Col target(kAction, 0.0);
  for (int i = 0; i < kAction; ++i) target[i] = std::max(c.v[i], 0.0);
  const double n = norm(target);
  for (int i = 0; i < kAction; ++i) EXPECT_NEAR(w[i], target[i] / n, 1e-9) << i;
  // A zero push, a zero column and a column parallel to the push do not move.
  Col zero(kAction, 0.0), a = c.w;
  revreplay::model::flow_column_l2(kAction, a.data(), zero.data(), 5.0);
  EXPECT_EQ(a, c.w);
  Col z = zero;
  revreplay::model::flow_column_l2(kAction, z.data(), c.v.data(), 5.0);
  EXPECT_EQ(z, zero);
  Col p = target, q = target;
  for (double& x : p) x /= n;
  for (double& x : q) x /= n;
  revreplay::model::flow_column_l2(kAction, p.data(), c.v.data(), 5.0);
  for (int i = 0; i < kAction; ++i) EXPECT_NEAR(p[i], q[i], 1e-15);
}

TEST(WeightFlow, UnconstrainedFlowIsLinear) {
  Col w(kAction, 0.5), v(kAction);
  for (int i = 0; i < kAction; ++i) v[i] = i - 30.0;
  revreplay::model::flow_column_l1(kAction, w.data(), v.data(), 0.25);
  for (int i = 0; i < kAction; ++i) EXPECT_DOUBLE_EQ(w[i], 0.5 + 0.25 * (i - 30.0));
}
