// Reversal learning: the water maze until trial goal.move_after_trial, then the goal moves to
// (goal.moved_x, goal.moved_y) for the remaining trials.
#include <charconv>
#include <cmath>

#include "common/errors.hpp"
#include "model/task/kind.hpp"

namespace revreplay::model::task {
namespace {

class Reversal final : public Kind {
 public:
  std::string summary() const override {
    return "reversal learning, the goal moves to (goal.moved_x, goal.moved_y) after trial goal.move_after_trial";
  }
  GoalRegion goal(const Params& p, int trial) const override {
    if (trial > p.goal_move_after) return {p.goal_moved_x, p.goal_moved_y, p.goal_half_width};
    return {p.goal_x, p.goal_y, p.goal_half_width};
  }
  void validate(const Params& p) const override {
    const double cx = std::fabs(p.goal_moved_x) + p.goal_half_width, cy = std::fabs(p.goal_moved_y) + p.goal_half_width;
    if (std::hypot(cx, cy) >= p.arena_radius)
      throw InputError("inconsistent parameters: task.kind = reversal: the moved goal square at (" + num(p.goal_moved_x) +
                       ", " + num(p.goal_moved_y) + ") with half width " + num(p.goal_half_width) +
                       " does not fit inside the arena (radius " + num(p.arena_radius) + ")");
  }

 private:
  static std::string num(double v) {  // shortest round-trip text
    char buf[32];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
  }
};

}  // namespace

const Kind& reversal_task() {
  static const Reversal k;
  return k;
}

}  // namespace revreplay::model::task
