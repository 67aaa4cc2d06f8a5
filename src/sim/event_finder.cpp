#include "sim/event_finder.hpp"

namespace revreplay::sim {

Located EventFinder::find(double t0, double t1) const {
  Located out;
  if (goal(t0) <= 0) return {Event::goal, t0};
  if (sonar(t0) <= 0) return {Event::wall, t0};
  // Knot intervals of the path inside [t0, t1].
  std::vector<double> cuts{t0};
  for (const auto& k : path_.knots())
    if (k.t > t0 && k.t < t1) cuts.push_back(k.t);
  cuts.push_back(t1);
  for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
    const double a = cuts[i], b = cuts[i + 1];
    const double tg = first_root([this](double t) { return goal(t); }, a, b, L_goal_, 0);
    const double ts = first_root([this](double t) { return sonar(t); }, a, b, L_sonar_, 0);
    if (tg < kNone || ts < kNone) {
      if (tg <= ts) return {Event::goal, tg};  // the goal wins a tie
      return {Event::wall, ts};
    }
  }
  return out;
}

HermitePath::Knot knot_of(double t, const body::Body& b) {
  const body::Pose q = b.pose();
  const body::Twist w = b.twist();
  return {t, q.x, q.y, q.theta, w.vx, w.vy, w.omega};
}

}  // namespace revreplay::sim
