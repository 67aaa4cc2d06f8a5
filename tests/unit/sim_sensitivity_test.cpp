// The switches of the sensitivity study (docs/results.md, "The residual differences"):
// protocol.decision_clock, protocol.reward_motion and body.wall_contact. Each leaves the default
// untouched, does what it says, and is refused where it does not apply.
#include <gtest/gtest.h>

#include <cmath>

#include "body/body.hpp"
#include "body/registry.hpp"
#include "common/errors.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

using namespace revreplay;

namespace {
// Counts the decisions of each trial and keeps the poses of the reward periods.
struct Watch final : sim::ExperimentObserver {
  std::vector<double> decision_times;  // the trial clock of every decision
  std::vector<body::Pose> reward_poses;
  bool wants_decisions() const override { return true; }
  double decide(const sim::ExperimentSpec&, int, const sim::DecisionPoint& d) override {
    decision_times.push_back(d.explore_time);
    return NAN;  // keep the network's own choice
  }
  bool wants_poses() const override { return true; }
  void pose(const sim::ExperimentSpec&, int, double, const body::Pose& q, int reward) override {
    if (reward == 1) reward_poses.push_back(q);
  }
};

sim::ExperimentResult run(const std::vector<std::string>& sets, sim::ExperimentObserver* obs = nullptr, int trials = 3) {
  std::vector<std::string> all = {"body.model=kinematic", "numerics.integrator=euler"};
  all.insert(all.end(), sets.begin(), sets.end());
  sim::ExperimentSpec spec;
  spec.seed = 4;
  spec.trials = trials;
  return sim::run_experiment(test::preset("reference", all), spec, obs);
}

void expect_same(const sim::ExperimentResult& a, const sim::ExperimentResult& b) {
  ASSERT_EQ(a.trials.size(), b.trials.size());
  for (std::size_t n = 0; n < a.trials.size(); ++n) {
    EXPECT_EQ(a.trials[n].time_to_goal, b.trials[n].time_to_goal) << "trial " << n + 1;
    EXPECT_EQ(a.trials[n].wall_hits, b.trials[n].wall_hits) << "trial " << n + 1;
    EXPECT_EQ(a.trials[n].mean_action_magnitude, b.trials[n].mean_action_magnitude) << "trial " << n + 1;
  }
  EXPECT_EQ(a.W_final, b.W_final);
}

void expect_refused(const std::vector<std::string>& sets, const std::string& key) {
  try {
    test::preset("reference", sets);
    FAIL() << "accepted " << key;
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
  }
}
}  // namespace

TEST(Sensitivity, RobotDecisionsEqualIterationDecisionsOnOneClock) {
  expect_same(run({}), run({"protocol.decision_clock=robot"}));
}

TEST(Sensitivity, RobotDecisionsComeEveryHalfSecondOfRobotTime) {
  // 0.015 s of robot time per iteration: 0.5 s of robot time is 33 iterations (0.33 s of
  // network time), against 50 iterations on the network clock.
  Watch it, rb;
  run({"protocol.robot_time_per_iteration=0.015"}, &it, 1);
  run({"protocol.robot_time_per_iteration=0.015", "protocol.decision_clock=robot"}, &rb, 1);
  ASSERT_GE(it.decision_times.size(), 2u);
  ASSERT_GE(rb.decision_times.size(), 2u);
  EXPECT_NEAR(it.decision_times[0], 0.5, 1e-9);
  EXPECT_NEAR(it.decision_times[1] - it.decision_times[0], 0.5, 1e-9);
  EXPECT_NEAR(rb.decision_times[0], 0.33, 1e-9);
  EXPECT_NEAR(rb.decision_times[1] - rb.decision_times[0], 0.33, 1e-9);
}

TEST(Sensitivity, DrivingThroughTheRewardPeriodMovesTheRobotButNotTheNetwork) {
  // The published update order reads no pose during the reward period (docs/model.md §N3), so
  // the results are bit-identical; the robot itself does move.
  Watch stopped, driving;
  const sim::ExperimentResult a = run({}, &stopped), b = run({"protocol.reward_motion=driving"}, &driving);
  expect_same(a, b);
  ASSERT_GE(stopped.reward_poses.size(), 150u);
  ASSERT_EQ(stopped.reward_poses.size(), driving.reward_poses.size());
  const body::Pose s0 = stopped.reward_poses.front();
  for (std::size_t k = 0; k < 150; ++k) EXPECT_EQ(stopped.reward_poses[k].x, s0.x);  // the first reward period: held
  double moved = 0;
  for (std::size_t k = 1; k < 150 && k < driving.reward_poses.size(); ++k)
    moved += std::hypot(driving.reward_poses[k].x - driving.reward_poses[k - 1].x, driving.reward_poses[k].y - driving.reward_poses[k - 1].y);
  EXPECT_GT(moved, 0.2) << "the robot did not drive on at 0.2 m/s";
}

TEST(Sensitivity, SwitchesAreRefusedWhereTheyDoNotApply) {
  expect_refused({"protocol.decision_clock=robot"}, "protocol.decision_clock");                 // CVODE: one clock
  expect_refused({"protocol.reward_motion=driving", "numerics.integrator=cvode"}, "protocol.reward_motion");
  expect_refused({"body.model=kinematic", "body.wall_contact=box"}, "body.wall_contact");
  expect_refused({"numerics.integrator=euler", "wall.network=running"}, "wall.network");     // published loop
  expect_refused({"numerics.integrator=euler", "inhibition.enabled=true"}, "inhibition.enabled");
}

TEST(Sensitivity, TheChassisBoxMeetsTheWallBeforeTheDisc) {
  // Backing towards the wall from x = 0.5 facing -x: the disc (0.12 m around the axle) touches
  // at x = 0.88, the box's rear face (0.25 m behind the axle) at x = 0.75.
  for (const bool box : {false, true}) {
    SCOPED_TRACE(box ? "box" : "disc");
    body::BodyConfig cfg;
    cfg.box_contact = box;
    auto b = body::make_body("ode", cfg);
    b->reset({0.5, 0.0, M_PI});
    b->command(-0.1, 0.0);
    bool touched = false;
    for (int k = 0; k < 600; ++k) {
      b->step(0.01);
      touched = touched || b->wall_contact();
    }
    EXPECT_TRUE(touched);
    const double limit = box ? 0.75 : 0.88;
    EXPECT_LT(b->pose().x, limit + 0.01);
    EXPECT_GT(b->pose().x, limit - 0.03);
  }
}

TEST(Sensitivity, AStartPoseIsMovedInsideSoThatTheBoxFits) {
  // Rear towards the wall at x = 0.8: the disc fits (0.8 + 0.12 < 1), the box does not
  // (0.8 + 0.25 > 1) and the reset moves the robot towards the centre.
  body::BodyConfig cfg;
  auto disc = body::make_body("ode", cfg);
  cfg.box_contact = true;
  auto box = body::make_body("ode", cfg);
  disc->reset({0.8, 0.0, M_PI});
  box->reset({0.8, 0.0, M_PI});
  EXPECT_NEAR(disc->pose().x, 0.8, 1e-6);
  EXPECT_LT(box->pose().x, 1.0 - std::hypot(0.25, 0.08) + 1e-3);
  EXPECT_FALSE(box->wall_contact());
}
