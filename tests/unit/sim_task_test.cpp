// sim::Task: the water maze and the reversal task. The reversal task is the water maze until the
// goal moves, so the trials before the move are identical to the water maze's, bit for bit.
#include <gtest/gtest.h>

#include "common/errors.hpp"
#include "sim/closed_loop.hpp"
#include "sim/rng.hpp"
#include "sim/task.hpp"
#include "test_support.hpp"

using namespace revreplay;

namespace {
struct Events final : sim::ExperimentObserver {
  std::vector<std::pair<int, std::string>> e;
  void event(const sim::ExperimentSpec&, int trial, double, const std::string& name) override { e.emplace_back(trial, name); }
};
}  // namespace

TEST(Task, ReversalMovesTheGoalAfterTheChosenTrial) {
  const model::Params p = test::preset("reference", {"task.kind=reversal", "goal.move_after_trial=3", "goal.moved_x=-0.6",
                                                      "goal.moved_y=0.3"});
  const sim::Task task(p);
  for (int n = 1; n <= 3; ++n) {
    EXPECT_FALSE(task.moved(n));
    EXPECT_TRUE(task.in_goal(n, 0.0, 0.7));
    EXPECT_FALSE(task.in_goal(n, -0.6, 0.3));
  }
  for (int n = 4; n <= 6; ++n) {
    EXPECT_TRUE(task.moved(n));
    EXPECT_FALSE(task.in_goal(n, 0.0, 0.7));
    EXPECT_TRUE(task.in_goal(n, -0.6, 0.3));
    EXPECT_DOUBLE_EQ(task.goal_witness(n, {-0.6, 0.3, 0}), -p.goal_half_width);
    EXPECT_NEAR(task.goal_witness(n, {-0.6 + 0.15, 0.3, 0}), 0.0, 1e-12);
  }
  const sim::Task maze(test::preset("reference"));
  for (int n = 1; n <= 30; ++n) EXPECT_TRUE(maze.in_goal(n, 0.0, 0.7));
  // The same start poses (the same draws) for both tasks.
  sim::Rng a(5, {21}), b(5, {21});
  for (int n = 1; n <= 10; ++n) {
    const body::Pose qa = task.start_pose(n, a), qb = maze.start_pose(n, b);
    EXPECT_EQ(qa.x, qb.x);
    EXPECT_EQ(qa.theta, qb.theta);
  }
}

TEST(Task, ReversalEqualsTheWaterMazeUntilTheMove) {
  for (const char* engine : {"numerics.integrator=euler", "numerics.integrator=cvode"}) {
    SCOPED_TRACE(engine);
    const model::Params maze = test::preset("reference", {"body.model=kinematic", engine});
    const model::Params rev = test::preset("reference", {"body.model=kinematic", engine, "task.kind=reversal",
                                                          "goal.move_after_trial=2"});
    sim::ExperimentSpec spec;
    spec.seed = 3;
    spec.trials = 4;
    Events em, er;
    const sim::ExperimentResult a = sim::run_experiment(maze, spec, &em);
    const sim::ExperimentResult b = sim::run_experiment(rev, spec, &er);
    ASSERT_EQ(a.trials.size(), 4u);
    ASSERT_EQ(b.trials.size(), 4u);
    for (int n = 0; n < 2; ++n) {
      EXPECT_EQ(a.trials[n].time_to_goal, b.trials[n].time_to_goal) << "trial " << n + 1;
      EXPECT_EQ(a.trials[n].mean_action_magnitude, b.trials[n].mean_action_magnitude) << "trial " << n + 1;
    }
    EXPECT_NE(a.trials[2].time_to_goal, b.trials[2].time_to_goal) << "the moved goal changed nothing";
    int moved = 0;
    for (const auto& [trial, name] : er.e)
      if (name == "goal_moved") {
        ++moved;
        EXPECT_EQ(trial, 3);
      }
    EXPECT_EQ(moved, 1);
    for (const auto& [trial, name] : em.e) EXPECT_NE(name, "goal_moved");
  }
}

TEST(Task, AMovedGoalOutsideTheArenaIsRefused) {
  try {
    test::preset("reference", {"task.kind=reversal", "goal.moved_x=0.9", "goal.moved_y=0.3"});
    FAIL() << "accepted a goal outside the arena";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not fit inside the arena"), std::string::npos) << e.what();
  }
  EXPECT_NO_THROW(test::preset("reference", {"goal.moved_x=0.9"}));  // only checked for the reversal task
  std::string err;
  EXPECT_EQ(test::run_cli("params --ini --set task.kind=maze", &err), 2);
  EXPECT_NE(err.find("water_maze"), std::string::npos) << err;
}
