// Goal entry and the sonar threshold located exactly on a pose path (the continuous loop's
// event-located clock, sim/closed_loop.cpp): a Lipschitz-bounded scan of the path's knot
// intervals, then bisection, so that no event is stepped over. The bounds are the body's
// (body/registry.hpp, SpeedBounds): a body that moves faster than it declares could step over one.
#pragma once

#include <algorithm>
#include <limits>
#include <vector>

#include "body/arena.hpp"
#include "body/body.hpp"
#include "model/params.hpp"
#include "sim/pose_source.hpp"
#include "sim/task.hpp"

namespace revreplay::sim {

enum class Event { none, goal, wall };

struct Located {
  Event kind = Event::none;
  double t = 0;
};

// Earliest falling crossing of the goal or sonar witness on the path over [t0, t1]. A witness
// with |dg/dt| <= L cannot reach 0 and return inside [a, b] if min(g(a), g(b)) > L (b - a) / 2,
// so intervals are split until that bound excludes a root or a sign change brackets one.
class EventFinder {
 public:
  // `b`: the body's speed bounds (body/registry.hpp). The goal witness is 1-Lipschitz in the
  // position of the axle centre; the sonar point is sonar_offset ahead and reads at most
  // sonar_max, so its range changes at most by v + omega (offset + max).
  EventFinder(const model::Params& p, const Task& task, const HermitePath& path, const body::SpeedBounds& b)
      : p_(p), task_(task), path_(path) {
    const double v = b.linear;
    const double w = b.angular;
    L_goal_ = v * kBoundMargin;
    L_sonar_ = (v + w * (p.sonar_offset + p.sonar_max)) * kBoundMargin;
  }

  void set_trial(int trial) { trial_ = trial; }
  double goal(double t) const { return task_.goal_witness(trial_, path_.pose_at(t)); }
  double sonar(double t) const {
    return body::sonar_range(path_.pose_at(t), p_.arena_radius, p_.sonar_offset, p_.sonar_max) - p_.sonar_threshold;
  }

  Located find(double t0, double t1) const;

 private:
  static constexpr double kNone = std::numeric_limits<double>::infinity();
  static constexpr double kBoundMargin = 1.05;  // the bounds are taken 5 % larger (round-off, contact)
  static constexpr int kMaxDepth = 40;          // interval halvings before an interval is given up
  static constexpr double kMinInterval = 1e-9;  // s, an interval this short is not split further
  static constexpr double kResolution = 1e-12;  // s, bisection stops at this width
  static constexpr int kMaxBisections = 100;

  template <class G>
  double first_root(G g, double a, double b, double L, int depth) const {
    const double ga = g(a), gb = g(b);
    if (ga > 0 && gb <= 0) return bisect(g, a, b);
    if (std::min(ga, gb) > L * (b - a) / 2 || depth > kMaxDepth || b - a < kMinInterval) return kNone;
    const double m = 0.5 * (a + b);
    const double left = first_root(g, a, m, L, depth + 1);
    if (left < kNone) return left;
    return first_root(g, m, b, L, depth + 1);
  }

  template <class G>
  double bisect(G g, double a, double b) const {
    for (int i = 0; i < kMaxBisections && b - a > kResolution; ++i) {
      const double m = 0.5 * (a + b);
      if (g(m) > 0) a = m;
      else b = m;
    }
    return b;  // first time with g <= 0 (to 1e-12 s)
  }

  const model::Params& p_;
  const Task& task_;
  const HermitePath& path_;
  int trial_ = 1;
  double L_goal_, L_sonar_;
};

// The knot of a body's pose and twist at time t.
HermitePath::Knot knot_of(double t, const body::Body& b);

}  // namespace revreplay::sim
