// The paper's water maze: one hidden square goal for every trial.
#include "model/task/kind.hpp"

namespace revreplay::model::task {
namespace {

class WaterMaze final : public Kind {
 public:
  std::string summary() const override { return "the paper's water maze, one hidden goal (goal.x, goal.y) for every trial"; }
  GoalRegion goal(const Params& p, int) const override { return {p.goal_x, p.goal_y, p.goal_half_width}; }
};

}  // namespace

const Kind& water_maze_task() {
  static const WaterMaze k;
  return k;
}

}  // namespace revreplay::model::task
