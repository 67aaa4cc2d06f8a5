#include "sim/task.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/rng.hpp"

namespace revreplay::sim {

Task::Task(const model::Params& p) : p_(p), kind_(model::task::kind(p)) {}

bool Task::moved(int trial) const {
  if (trial <= 1) return false;
  const GoalRegion a = goal(1), b = goal(trial);
  return a.x != b.x || a.y != b.y || a.half_width != b.half_width;
}

bool Task::in_goal(int trial, double x, double y) const {
  const GoalRegion g = goal(trial);
  return std::fabs(x - g.x) < g.half_width && std::fabs(y - g.y) < g.half_width;
}

double Task::goal_witness(int trial, const body::Pose& q) const {
  const GoalRegion g = goal(trial);
  return std::max(std::fabs(q.x - g.x), std::fabs(q.y - g.y)) - g.half_width;
}

body::Pose Task::start_pose(int trial, Rng& rng) const {
  if (trial == 1) return {p_.start1_x, p_.start1_y, p_.start1_theta};
  body::Pose s;
  s.x = rng.uniform(-p_.start_x_half, p_.start_x_half);
  s.y = rng.uniform_left_open(p_.start_y_min, p_.start_y_max);
  s.theta = rng.uniform(0.0, 2 * std::numbers::pi);
  return s;
}

}  // namespace revreplay::sim
