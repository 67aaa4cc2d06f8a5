#include "sim/task.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "sim/rng.hpp"

namespace revreplay::sim {

Task::Task(const model::Params& p)
    : kind_(p.task_kind),
      goal_{p.goal_x, p.goal_y, p.goal_half_width},
      moved_{p.goal_moved_x, p.goal_moved_y, p.goal_half_width},
      move_after_(p.goal_move_after),
      timeout_(p.timeout),
      arena_radius_(p.arena_radius),
      start1_x_(p.start1_x),
      start1_y_(p.start1_y),
      start1_theta_(p.start1_theta),
      start_x_half_(p.start_x_half),
      start_y_min_(p.start_y_min),
      start_y_max_(p.start_y_max) {}

bool Task::in_goal(int trial, double x, double y) const {
  const GoalRegion& g = goal(trial);
  return std::fabs(x - g.x) < g.half_width && std::fabs(y - g.y) < g.half_width;
}

double Task::goal_witness(int trial, const body::Pose& q) const {
  const GoalRegion& g = goal(trial);
  return std::max(std::fabs(q.x - g.x), std::fabs(q.y - g.y)) - g.half_width;
}

body::Pose Task::start_pose(int trial, Rng& rng) const {
  if (trial == 1) return {start1_x_, start1_y_, start1_theta_};
  body::Pose s;
  s.x = rng.uniform(-start_x_half_, start_x_half_);
  s.y = rng.uniform_left_open(start_y_min_, start_y_max_);
  s.theta = rng.uniform(0.0, 2 * std::numbers::pi);
  return s;
}

}  // namespace revreplay::sim
