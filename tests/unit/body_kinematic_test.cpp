// Kinematic unicycle body: exact kinematics, wheel saturation, sonar, wall, save/restore.
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include "body/arena.hpp"
#include "body/body.hpp"
#include "body/registry.hpp"
#include "body_random_walk.hpp"

namespace revreplay::body {
namespace {

constexpr double kPi = std::numbers::pi;

// Random-walk controller of the acceptance criteria: forward 0.2 m/s with a proportional heading
// controller towards a random target renewed every 0.5 s; sonar < 0.03 m: back up at 0.1 m/s for
// 1 s, then turn at 2 rad/s for 1.5 s.
using testing::RandomWalk;

// Heading change accumulated without wrapping.
struct HeadingTracker {
  double last, total = 0;
  explicit HeadingTracker(double theta) : last(theta) {}
  void update(double theta) {
    total += wrap_pi(theta - last);
    last = theta;
  }
};

TEST(BodyKinematic, StraightSpeedIsExact) {
  auto b = make_body("kinematic", BodyConfig{});
  b->reset(Pose{-0.5, 0.1, 0.0});
  b->command(0.2, 0.0);
  b->step(0.5);
  const Pose p0 = b->pose();
  for (int i = 0; i < 300; ++i) b->step(0.01);
  const Pose p1 = b->pose();
  const double v = std::hypot(p1.x - p0.x, p1.y - p0.y) / 3.0;
  EXPECT_NEAR(v, 0.2, 0.2 * 1e-9);
  EXPECT_NEAR(p1.y, 0.1, 1e-12);
  EXPECT_NEAR(b->twist().vx, 0.2, 1e-12);
  EXPECT_NEAR(b->time(), 3.5, 1e-12);
}

TEST(BodyKinematic, TurnRatesAreExact) {
  for (const auto& [v, w] : {std::pair{0.2, 1.0}, std::pair{0.0, 2.0}}) {
    auto b = make_body("kinematic", BodyConfig{});
    b->reset(Pose{0, 0, 1.0});
    b->command(v, w);
    b->step(0.5);
    HeadingTracker h(b->pose().theta);
    for (int i = 0; i < 300; ++i) {
      b->step(0.01);
      h.update(b->pose().theta);
    }
    EXPECT_NEAR(h.total / 3.0, w, 1e-9) << "v=" << v;
    EXPECT_NEAR(b->twist().omega, w, 1e-12);
  }
}

TEST(BodyKinematic, ArcIsExactAndIndependentOfStepSplit) {
  // A full circle of radius v/omega brings the robot back to its start, whatever the step.
  auto a = make_body("kinematic", BodyConfig{});
  auto b = make_body("kinematic", BodyConfig{});
  a->reset(Pose{0.1, -0.2, 0.3});
  b->reset(Pose{0.1, -0.2, 0.3});
  a->command(0.1, 1.0);
  b->command(0.1, 1.0);
  a->step(2 * kPi);
  for (int i = 0; i < 1000; ++i) b->step(2 * kPi / 1000);
  for (const Body* x : {a.get(), b.get()}) {
    EXPECT_NEAR(x->pose().x, 0.1, 1e-12);
    EXPECT_NEAR(x->pose().y, -0.2, 1e-12);
    EXPECT_NEAR(wrap_pi(x->pose().theta - 0.3), 0.0, 1e-12);
  }
  // Half a circle: the robot is on the far side, 2 v/omega away.
  a->reset(Pose{0, 0, 0});
  a->command(0.1, 1.0);
  a->step(kPi);
  EXPECT_NEAR(a->pose().x, 0.0, 1e-12);
  EXPECT_NEAR(a->pose().y, 0.2, 1e-12);
  EXPECT_NEAR(a->pose().theta, kPi, 1e-12);
}

TEST(BodyKinematic, EachWheelSaturatesIndependently) {
  BodyConfig cfg;
  auto b = make_body("kinematic", cfg);
  b->reset(Pose{0, 0, 0});
  // vr = 0.4 + 2 * 0.082 = 0.564 -> 0.4, vl = 0.236: v = 0.318, omega = 0.164 / 0.164 = 1.
  b->command(0.4, 2.0);
  b->step(0.01);
  EXPECT_NEAR(b->twist().omega, 1.0, 1e-12);
  EXPECT_NEAR(std::hypot(b->twist().vx, b->twist().vy), 0.318, 1e-12);
  // Both saturate: pure forward at the limit.
  b->command(5.0, 0.0);
  b->step(0.01);
  EXPECT_NEAR(std::hypot(b->twist().vx, b->twist().vy), cfg.max_wheel_speed, 1e-12);
  EXPECT_EQ(b->twist().omega, 0.0);
  // Pure turn beyond the limit: omega = 2 * 0.4 / 0.164.
  b->command(0.0, 10.0);
  b->step(0.01);
  EXPECT_NEAR(b->twist().omega, 2 * cfg.max_wheel_speed / cfg.wheel_track, 1e-12);
}

TEST(BodyKinematic, SonarMatchesAnalyticRange) {
  BodyConfig cfg;
  auto b = make_body("kinematic", cfg);
  const Pose poses[] = {{0, 0, 0},        {0.3, 0.2, 0.5},   {-0.4, 0.1, 2.5},
                        {0.2, -0.5, 4.0}, {0.5, 0.5, 0.785}, {0.0, 0.0, 4.712}};
  for (const Pose& p : poses) {
    b->reset(p);
    EXPECT_DOUBLE_EQ(b->sonar(),
                     sonar_range(b->pose(), cfg.arena_radius, cfg.sonar_offset, cfg.sonar_max));
  }
  b->reset(Pose{0.5, 0.5, 0.785});
  EXPECT_NEAR(b->sonar(), 1.0 - std::hypot(0.5, 0.5) - 0.15, 1e-3);
}

TEST(BodyKinematic, NeverLeavesArenaInTenMinuteRandomWalk) {
  BodyConfig cfg;
  auto b = make_body("kinematic", cfg);
  b->reset(Pose{0, 0, 0});
  RandomWalk ctl(7);
  const double dt = 0.01;
  int contacts = 0;
  double max_r = 0;
  for (int i = 0; i < 60000; ++i) {
    ctl.control(*b);
    b->step(dt);
    const Pose p = b->pose();
    const double r = std::hypot(p.x, p.y);
    max_r = std::max(max_r, r);
    ASSERT_LT(r + 0.05, cfg.arena_radius) << "t=" << b->time();
    ASSERT_LE(r, cfg.arena_radius - 0.12 + 1e-9);
    const double nose = std::hypot(p.x + cfg.sonar_offset * std::cos(p.theta),
                                   p.y + cfg.sonar_offset * std::sin(p.theta));
    ASSERT_LE(nose, cfg.arena_radius + 1e-9);
    contacts += b->wall_contact() ? 1 : 0;
  }
  EXPECT_NEAR(b->time(), 600.0, 1e-6);
  EXPECT_GT(max_r, 0.5);  // it did explore
  RecordProperty("wall_contact_steps", contacts);
}

TEST(BodyKinematic, WallContactWhenDrivenIntoWall) {
  BodyConfig cfg;
  auto b = make_body("kinematic", cfg);
  b->reset(Pose{0, 0, 0});
  b->command(0.2, 0.0);
  for (int i = 0; i < 200; ++i) {  // 2 s: nose at 0.55 m, no contact yet
    b->step(0.01);
    ASSERT_FALSE(b->wall_contact());
  }
  bool touched = false;
  for (int i = 0; i < 400; ++i) {
    b->step(0.01);
    touched = touched || b->wall_contact();
  }
  EXPECT_TRUE(touched);
  EXPECT_TRUE(b->wall_contact());  // still pushing
  EXPECT_NEAR(b->pose().x, cfg.arena_radius - cfg.sonar_offset, 1e-6);
  EXPECT_NEAR(b->sonar(), 0.0, 1e-6);
  EXPECT_NEAR(b->twist().vx, 0.0, 1e-6);  // blocked
  // Backing off clears the contact.
  b->command(-0.1, 0.0);
  b->step(0.1);
  EXPECT_FALSE(b->wall_contact());
  // Reset clears it too.
  b->command(0.2, 0.0);
  b->step(0.1);
  EXPECT_TRUE(b->wall_contact());
  b->reset(Pose{0, 0, 0});
  EXPECT_FALSE(b->wall_contact());
}

TEST(BodyKinematic, SlidesAlongWallWhenDrivenObliquely) {
  BodyConfig cfg;
  auto b = make_body("kinematic", cfg);
  b->reset(Pose{0.5, 0, 1.0});  // heading up and outwards
  b->command(0.2, 0.0);
  for (int i = 0; i < 1000; ++i) {
    b->step(0.01);
    const Pose p = b->pose();
    ASSERT_LE(std::hypot(p.x, p.y), cfg.arena_radius - 0.12 + 1e-9);
  }
  EXPECT_TRUE(b->wall_contact());
}

TEST(BodyKinematic, SaveRestoreReproducesTrajectory) {
  BodyConfig cfg;
  auto b = make_body("kinematic", cfg);
  b->reset(Pose{0, 0, 0});
  RandomWalk ctl(11);
  for (int i = 0; i < 2000; ++i) {
    ctl.control(*b);
    b->step(0.01);
  }
  const std::vector<double> saved = b->save();
  RandomWalk ctl_copy = ctl;
  std::vector<std::vector<double>> first;
  for (int i = 0; i < 1500; ++i) {
    ctl.control(*b);
    b->step(0.01);
    first.push_back(b->save());
  }
  b->restore(saved);
  for (int i = 0; i < 1500; ++i) {
    ctl_copy.control(*b);
    b->step(0.01);
    ASSERT_EQ(b->save(), first[static_cast<std::size_t>(i)]) << "step " << i;
  }
  EXPECT_THROW(b->restore(std::vector<double>{1.0, 2.0}), std::invalid_argument);
}

TEST(BodyKinematic, TimeAccumulatesAcrossResetAndSteps) {
  auto b = make_body("kinematic", BodyConfig{});
  b->step(0.25);
  b->reset(Pose{0.1, 0, 0});
  b->step(0.5);
  EXPECT_DOUBLE_EQ(b->time(), 0.75);
  EXPECT_EQ(b->name(), "kinematic");
  EXPECT_GE(b->pose().theta, 0.0);
  b->reset(Pose{0, 0, -0.5});
  EXPECT_NEAR(b->pose().theta, 2 * kPi - 0.5, 1e-12);
}

}  // namespace
}  // namespace revreplay::body
