#include "sim/preflight.hpp"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <memory>
#include <string>

#include "body/registry.hpp"
#include "common/errors.hpp"
#include "sim/closed_loop.hpp"
#include "sim/task.hpp"

namespace revreplay::sim {
namespace {

// Placed poses this close to the requested one count as the same place.
constexpr double kPlaceTolerance = 1e-9;  // m
// Goal reachability is tested this fraction of the half width inside the square's nearest edge.
constexpr double kGoalInset = 1e-6;

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

std::string point(double x, double y) { return "(" + num(x) + ", " + num(y) + ")"; }

bool stands(body::Body& b, const body::Pose& q, body::Pose* placed) {
  b.reset(q);
  const body::Pose r = b.pose();
  if (placed) *placed = r;
  return std::hypot(r.x - q.x, r.y - q.y) <= kPlaceTolerance;
}

bool reaches(body::Body& b, const GoalRegion& g) {
  const double h = g.half_width * (1 - kGoalInset);
  b.reset({std::clamp(0.0, g.x - h, g.x + h), std::clamp(0.0, g.y - h, g.y + h), 0.0});
  const body::Pose r = b.pose();
  return std::fabs(r.x - g.x) < g.half_width && std::fabs(r.y - g.y) < g.half_width;  // (Task::in_goal)
}

std::unique_ptr<body::Body> make_body(const model::Params& p) { return body::registry().at(p.body_model).make(body_config(p)); }

}  // namespace

bool can_stand(const model::Params& p, const body::Pose& q, body::Pose* placed) { return stands(*make_body(p), q, placed); }

bool can_reach(const model::Params& p, const GoalRegion& g) { return reaches(*make_body(p), g); }

void preflight(const model::Params& p) {
  const body::BodyConfig cfg = body_config(p);
  const std::string name = body::registry().names()[std::size_t(p.body_model)];
  std::unique_ptr<body::Body> b;
  try {
    b = body::registry().at(p.body_model).make(cfg);
  } catch (const InputError& e) {
    throw InputError(std::string("inconsistent parameters: ") + e.what());
  }
  const std::string arena = " in an arena of radius " + num(p.arena_radius) + " m (body.model = " + name + ")";
  // Trial 1 starts where the parameters say, or the run is refused.
  body::Pose q;
  if (!stands(*b, {p.start1_x, p.start1_y, p.start1_theta}, &q))
    throw InputError("inconsistent parameters: start.first_x, start.first_y = " + point(p.start1_x, p.start1_y) +
                     ": the robot cannot stand there" + arena + "; it would be placed at " + point(q.x, q.y));
  // Every goal can be reached: the point of the goal square nearest the centre (a hair inside).
  const Task task(p);
  for (int trial : {1, p.goal_move_after + 1}) {
    if (trial > 1 && !task.moved(trial)) continue;
    const GoalRegion g = task.goal(trial);
    if (!reaches(*b, g))
      throw InputError("inconsistent parameters: the goal square of trial " + std::to_string(trial) + " (centre " +
                       point(g.x, g.y) + ", half width " + num(g.half_width) + ") lies where the robot cannot reach" +
                       arena + "; move the goal (goal.x, goal.y" +
                       std::string(trial > 1 ? ", goal.moved_x, goal.moved_y" : "") + ") inwards");
  }
}

std::string preflight_key(const model::Params& p) {
  const body::BodyConfig c = body_config(p);
  std::string key = std::to_string(p.body_model);
  for (long v : {long(p.task_kind), long(p.goal_move_after), long(c.box_contact)}) {
    key += ',';
    key += std::to_string(v);
  }
  for (double v : {c.arena_radius, c.mass, c.wheel_track, c.wheel_diameter, c.max_wheel_speed, c.sonar_offset, c.sonar_max,
                   c.physics_dt, p.start1_x, p.start1_y, p.start1_theta, p.goal_x, p.goal_y, p.goal_half_width,
                   p.goal_moved_x, p.goal_moved_y}) {
    key += ',';
    key += num(v);
  }
  return key;
}

}  // namespace revreplay::sim
