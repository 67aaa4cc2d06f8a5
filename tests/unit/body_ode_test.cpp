// ODE MiRo-e body: commanded speed and turn rates, sonar against the wall geometry, the arena
// keeps the robot in, wall contact, save/restore, determinism across threads, and agreement with
// the kinematic body.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <numbers>
#include <random>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "body/arena.hpp"
#include "body/body.hpp"
#include "body/registry.hpp"
#include "body_random_walk.hpp"

namespace revreplay::body {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kDt = 0.01;  // control step of these tests
// save() layout of the ODE body: 6 header entries, then per body (chassis, left wheel, right
// wheel) position, quaternion, linear and angular velocity.
constexpr std::size_t kHeader = 6, kPerBody = 13;
constexpr std::size_t kChassisZ = kHeader + 2;

// Random-walk controller of the acceptance criteria (same as in body_kinematic_test.cpp).
using testing::RandomWalk;

BodyConfig config(double physics_dt) {
  BodyConfig c;
  c.physics_dt = physics_dt;
  return c;
}

class BodyOdeStep : public ::testing::TestWithParam<double> {};

TEST_P(BodyOdeStep, StraightSpeedWithinTwoPercent) {
  auto b = make_body("ode", config(GetParam()));
  b->reset(Pose{-0.7, 0.05, 0.0});
  b->command(0.2, 0.0);
  b->step(0.5);  // start-up
  const Pose p0 = b->pose();
  for (int i = 0; i < 300; ++i) b->step(kDt);
  const Pose p1 = b->pose();
  const double v = std::hypot(p1.x - p0.x, p1.y - p0.y) / 3.0;
  EXPECT_NEAR(v, 0.2, 0.2 * 0.02);
  EXPECT_NEAR(v, 0.2, 0.2 * 0.001) << "much worse than measured when written";
  EXPECT_NEAR(p1.y, 0.05, 1e-3);
  EXPECT_NEAR(wrap_pi(p1.theta), 0.0, 1e-3);
  EXPECT_NEAR(b->twist().vx, 0.2, 0.2 * 0.02);
  RecordProperty("speed", std::to_string(v));
}

TEST_P(BodyOdeStep, TurnRatesWithinFivePercent) {
  for (const auto& [v, w] : {std::pair{0.2, 1.0}, std::pair{0.0, 2.0}}) {
    auto b = make_body("ode", config(GetParam()));
    b->reset(Pose{0, 0, 0.3});
    b->command(v, w);
    b->step(0.5);
    const Pose start = b->pose();
    double last = start.theta, total = 0;
    for (int i = 0; i < 300; ++i) {
      b->step(kDt);
      total += wrap_pi(b->pose().theta - last);
      last = b->pose().theta;
    }
    const double rate = total / 3.0;
    EXPECT_NEAR(rate, w, w * 0.05) << "v=" << v;
    EXPECT_NEAR(rate, w, w * 0.002) << "v=" << v << ": much worse than measured when written";
    if (v == 0.0) {  // turning on the spot: the axle centre stays put
      EXPECT_LT(std::hypot(b->pose().x - start.x, b->pose().y - start.y), 2e-3);
    } else {  // the arc has radius v / omega and the speed is v
      EXPECT_NEAR(std::hypot(b->twist().vx, b->twist().vy), v, v * 0.02);
    }
  }
}

INSTANTIATE_TEST_SUITE_P(BodyOdePhysicsDt, BodyOdeStep, ::testing::Values(0.002, 0.005, 0.01));

TEST(BodyOde, SonarMatchesAnalyticRange) {
  const BodyConfig cfg;
  auto b = make_body("ode", cfg);
  const Pose poses[] = {{0, 0, 0},         {0.3, 0.2, 0.5},   {-0.4, 0.1, 2.5},  {0.2, -0.5, 4.0},
                        {0.5, 0.5, 0.785}, {0.0, 0.0, 4.712}, {-0.6, -0.3, 3.3}, {0.1, 0.6, 1.2},
                        {0.62, -0.1, 5.9}, {-0.2, 0.55, 2.0}};
  for (const Pose& p : poses) {
    b->reset(p);
    for (int settle = 0; settle < 2; ++settle) {  // just placed, then after 0.3 s at rest
      const double expect =
          sonar_range(b->pose(), cfg.arena_radius, cfg.sonar_offset, cfg.sonar_max);
      EXPECT_NEAR(b->sonar(), expect, 5e-3) << p.x << " " << p.y << " " << p.theta;
      EXPECT_NEAR(b->sonar(), expect, 5e-4) << "much worse than the 0.1 mm polygon error";
      b->step(0.3);
    }
  }
  // Nose outside the arena reads 0 (reset() would move such a pose inside, so shift a saved
  // state by hand).
  b->reset(Pose{0.8, 0, 0});
  std::vector<double> s = b->save();
  for (std::size_t i = 0; i < 3; ++i) s[kHeader + kPerBody * i] += 0.1;
  b->restore(s);
  EXPECT_NEAR(b->pose().x, 0.9, 1e-9);
  EXPECT_EQ(b->sonar(), 0.0);
  // Far from the wall the reading saturates at sonar_max.
  BodyConfig big = cfg;
  big.arena_radius = 3.0;
  auto c = make_body("ode", big);
  c->reset(Pose{0, 0, 1.0});
  EXPECT_EQ(c->sonar(), big.sonar_max);
}

TEST(BodyOde, NeverLeavesArenaInTenMinuteRandomWalk) {
  const BodyConfig cfg;
  auto b = make_body("ode", cfg);
  b->reset(Pose{0, 0, 0});
  RandomWalk ctl(7);
  int contacts = 0, backups = 0;
  double max_r = 0, max_sonar_err = 0;
  bool was_close = false;
  for (int i = 0; i < 60000; ++i) {
    ctl.control(*b);
    b->step(kDt);
    const Pose p = b->pose();
    const double r = std::hypot(p.x, p.y);
    max_r = std::max(max_r, r);
    ASSERT_LT(r + 0.05, cfg.arena_radius) << "t=" << b->time();
    const double z = b->save()[kChassisZ];
    ASSERT_NEAR(z, 0.08, 5e-3) << "chassis not upright at t=" << b->time();
    const double expect = sonar_range(p, cfg.arena_radius, cfg.sonar_offset, cfg.sonar_max);
    max_sonar_err = std::max(max_sonar_err, std::abs(b->sonar() - expect));
    contacts += b->wall_contact() ? 1 : 0;
    const bool close = b->sonar() < 0.03;
    backups += close && !was_close ? 1 : 0;
    was_close = close;
  }
  EXPECT_NEAR(b->time(), 600.0, 1e-6);
  EXPECT_GT(max_r, 0.6);   // it explored
  EXPECT_GT(backups, 10);  // and met the wall repeatedly
  EXPECT_LT(max_sonar_err, 5e-3);
  RecordProperty("wall_contact_steps", contacts);
  RecordProperty("max_sonar_error_um", static_cast<int>(max_sonar_err * 1e6));
}

TEST(BodyOde, WallContactWhenDrivenIntoWall) {
  const BodyConfig cfg;
  auto b = make_body("ode", cfg);
  b->reset(Pose{0, 0, 0});
  b->command(0.2, 0.0);
  for (int i = 0; i < 200; ++i) {  // 2 s: nose at about 0.55 m
    b->step(kDt);
    ASSERT_FALSE(b->wall_contact());
  }
  bool touched = false;
  for (int i = 0; i < 400; ++i) {
    b->step(kDt);
    touched = touched || b->wall_contact();
    ASSERT_LT(b->pose().x, cfg.arena_radius - cfg.sonar_offset + 2e-3);
  }
  EXPECT_TRUE(touched);
  EXPECT_TRUE(b->wall_contact());  // still pushing
  EXPECT_NEAR(b->pose().x, cfg.arena_radius - cfg.sonar_offset, 2e-3);
  EXPECT_LT(b->sonar(), 2e-3);
  EXPECT_LT(std::abs(b->twist().vx), 0.01);  // blocked
  b->command(-0.1, 0.0);
  for (int i = 0; i < 30; ++i) b->step(kDt);
  EXPECT_FALSE(b->wall_contact());
  b->reset(Pose{0, 0, 0});
  EXPECT_FALSE(b->wall_contact());
}

// Record (pose, twist, sonar, contact) after each control step.
std::vector<double> trace(Body& b, RandomWalk& ctl, int steps, double dt) {
  std::vector<double> out;
  for (int i = 0; i < steps; ++i) {
    ctl.control(b);
    b.step(dt);
    const Pose p = b.pose();
    const Twist t = b.twist();
    out.insert(out.end(), {b.time(), p.x, p.y, p.theta, t.vx, t.vy, t.omega, b.sonar(),
                           b.wall_contact() ? 1.0 : 0.0});
  }
  return out;
}

TEST(BodyOde, SaveRestoreReproducesTrajectory) {
  auto b = make_body("ode", BodyConfig{});
  b->reset(Pose{0.3, -0.2, 1.0});
  RandomWalk ctl(11);
  // Save at several points of a random walk and replay from each, bit for bit.
  for (int round = 0; round < 6; ++round) {
    trace(*b, ctl, 700, kDt);
    const std::vector<double> saved = b->save();
    RandomWalk ctl_copy = ctl;
    const std::vector<double> first = trace(*b, ctl, 150, kDt);
    const std::vector<double> after = b->save();
    b->restore(saved);
    ASSERT_EQ(b->save(), saved);
    const std::vector<double> second = trace(*b, ctl_copy, 150, kDt);
    ASSERT_EQ(first, second) << "round " << round;
    ASSERT_EQ(after, b->save());
  }
  // The same across a collision with the wall (saved just before it).
  b->reset(Pose{0.7, 0.1, 0.4});
  b->command(0.2, 0.3);
  b->step(0.2);
  ASSERT_FALSE(b->wall_contact());
  const std::vector<double> saved = b->save();
  std::vector<double> first;
  for (int i = 0; i < 100; ++i) {
    b->step(kDt);
    first.insert(first.end(), {b->pose().x, b->pose().y, b->pose().theta, b->sonar(),
                               b->wall_contact() ? 1.0 : 0.0});
  }
  EXPECT_TRUE(b->wall_contact());
  b->restore(saved);
  for (int i = 0; i < 100; ++i) {
    b->step(kDt);
    const std::vector<double> now = {b->pose().x, b->pose().y, b->pose().theta, b->sonar(),
                                     b->wall_contact() ? 1.0 : 0.0};
    ASSERT_TRUE(std::equal(now.begin(), now.end(), first.begin() + 5 * i)) << "step " << i;
  }
  // Rolling back a step and re-taking it in two pieces (event location) stays close.
  const std::vector<double> s = b->save();
  b->step(kDt);
  const Pose whole = b->pose();
  const double t_whole = b->time();
  b->restore(s);
  b->step(0.37 * kDt);
  b->step(0.63 * kDt);
  EXPECT_NEAR(b->pose().x, whole.x, 1e-5);
  EXPECT_NEAR(b->pose().y, whole.y, 1e-5);
  EXPECT_DOUBLE_EQ(b->time(), t_whole);
  EXPECT_THROW(b->restore(std::vector<double>(3, 0.0)), std::invalid_argument);
}

TEST(BodyOde, OddStepsAddUpExactly) {
  auto b = make_body("ode", BodyConfig{});
  b->command(0.1, 0.5);
  double t = 0;
  for (double dt : {0.0123, 1e-7, 0.005, 0.0050000001, 0.031, 0.001}) {
    b->step(dt);
    t += dt;
  }
  EXPECT_EQ(b->time(), t);
  EXPECT_TRUE(std::isfinite(b->pose().x));
  EXPECT_LT(std::abs(b->twist().vx), 0.2);
}

TEST(BodyOde, BitIdenticalInConcurrentThreads) {
  auto run = [] {
    auto b = make_body("ode", BodyConfig{});
    b->reset(Pose{0, 0, 0});
    RandomWalk ctl(3);
    std::vector<double> out = trace(*b, ctl, 1500, kDt);
    const std::vector<double> s = b->save();
    out.insert(out.end(), s.begin(), s.end());
    return out;
  };
  const std::vector<double> reference = run();
  constexpr int kThreads = 4;
  std::vector<std::vector<double>> results(kThreads);
  std::vector<std::thread> threads;
  for (int i = 0; i < kThreads; ++i) threads.emplace_back([&, i] { results[i] = run(); });
  for (auto& t : threads) t.join();
  for (const auto& r : results) EXPECT_EQ(r, reference);
}

TEST(BodyOde, BodyCreatedInOneThreadSteppedInAnother) {
  auto b = make_body("ode", BodyConfig{});
  b->command(0.2, 0.0);
  std::thread t([&] {
    for (int i = 0; i < 100; ++i) b->step(kDt);
  });
  t.join();
  EXPECT_NEAR(b->pose().x, 0.2 - 0.2 * 0.05, 0.02);
}

TEST(BodyOde, InadmissibleResetMovesInsideLikeKinematic) {
  const BodyConfig cfg;
  auto ode = make_body("ode", cfg);
  auto kin = make_body("kinematic", cfg);
  for (const Pose& p : {Pose{0.95, 0, 0}, Pose{0.5, 0.8, 3.0}, Pose{-0.2, -0.85, 4.0}}) {
    ode->reset(p);
    kin->reset(p);
    // Same place, up to the ODE nose being a 1 cm ball rather than a point.
    EXPECT_NEAR(ode->pose().x, kin->pose().x, 1e-2);
    EXPECT_NEAR(ode->pose().y, kin->pose().y, 1e-2);
    EXPECT_NEAR(ode->pose().theta, kin->pose().theta, 1e-12);
    EXPECT_LE(std::hypot(kin->pose().x, kin->pose().y), cfg.arena_radius - 0.12 - 1e-4 + 1e-12);
    const Pose placed = ode->pose();
    ode->step(0.5);  // at rest, clear of the wall: no kick
    EXPECT_LT(std::hypot(ode->pose().x - placed.x, ode->pose().y - placed.y), 2e-5);
    EXPECT_FALSE(ode->wall_contact());
  }
  ode->reset(Pose{0.95, 0, 0});
  EXPECT_NEAR(ode->pose().x, cfg.arena_radius - cfg.sonar_offset - 1e-4, 1e-9);
  EXPECT_NEAR(ode->sonar(), 1e-4, 1e-9);
}

TEST(BodyOde, AgreesWithKinematicBody) {
  const BodyConfig cfg;
  auto ode = make_body("ode", cfg);
  auto kin = make_body("kinematic", cfg);
  for (Body* b : {ode.get(), kin.get()}) {
    b->reset(Pose{-0.5, 0, 0});
    b->command(0.2, 0.0);
    for (int i = 0; i < 250; ++i) b->step(kDt);
    b->command(0.2, 1.0);
    for (int i = 0; i < 250; ++i) b->step(kDt);
  }
  const Pose a = ode->pose(), k = kin->pose();
  EXPECT_LT(std::hypot(a.x - k.x, a.y - k.y), 0.03);
  EXPECT_NEAR(wrap_pi(a.theta - k.theta), 0.0, 0.05);
  RecordProperty("position_gap_mm", static_cast<int>(1e3 * std::hypot(a.x - k.x, a.y - k.y)));
  EXPECT_EQ(ode->name(), "ode");
}

}  // namespace
}  // namespace revreplay::body
