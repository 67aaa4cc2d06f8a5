// The ODE MiRo at the wall: approached at any angle, it slides along the wall or its sonar fires
// and the published manoeuvre frees it; it is never pinned. The pinning diagnostic of the closed
// loop (sim::PinDetector, tested in sim_pin_detector_test.cpp) measures it, and the distance the ODE body covers in long random walks
// stays close to the kinematic body's (whose wall is frictionless).
#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>

#include "body/arena.hpp"
#include "body/body.hpp"
#include "body/registry.hpp"
#include "sim/episode.hpp"

using namespace revreplay;
using body::Pose;

namespace {

constexpr double kDt = 0.01;

// The published loop's controller: forward at 0.2 m/s with heading gain 1/s towards a target;
// the target moves by U(-1, 1) rad every 2 s (or never, `fixed`); sonar < 3 cm: back up at
// 0.1 m/s for 1 s, turn at 2 rad/s until 2.5 s after the detection, then target = heading.
class PublishedWalk {
 public:
  PublishedWalk(unsigned seed, double target, bool fixed) : rng_(seed), target_(target), fixed_(fixed) {}
  // Commands the body for the next step; returns the commanded forward speed.
  double control(body::Body& b, double t) {
    if (mode_ == 0 && b.sonar() < 0.03) {
      mode_ = 1;
      since_ = t;
    }
    if (mode_ == 1 && t - since_ >= 2.5 - 1e-9) {
      mode_ = 0;
      target_ = b.pose().theta;
      next_ = t + 2.0;
    }
    if (mode_ == 1) {
      const bool back = t - since_ < 1.0 - 1e-9;
      b.command(back ? -0.1 : 0.0, back ? 0.0 : 2.0);
      return back ? 0.1 : 0.0;
    }
    if (!fixed_ && t >= next_) {
      target_ = b.pose().theta + std::uniform_real_distribution<double>(-1, 1)(rng_);
      next_ = t + 2.0;
    }
    b.command(0.2, body::wrap_pi(target_ - b.pose().theta));
    return 0.2;
  }

 private:
  std::mt19937_64 rng_;
  double target_;
  bool fixed_;
  int mode_ = 0;
  double since_ = 0, next_ = 0;
};

struct Walk {
  double pinned_s = 0, distance = 0;
  int manoeuvres = 0;
};

Walk walk(body::Body& b, const Pose& start, PublishedWalk ctl, double seconds) {
  b.reset(start);
  sim::PinDetector pins;
  Walk w;
  double t = 0;
  bool was = false;
  for (int i = 0; i < int(std::lround(seconds / kDt)); ++i) {
    const Pose a = b.pose();
    const double v = ctl.control(b, t);
    b.step(kDt);
    t += kDt;
    const Pose c = b.pose();
    const double d = std::hypot(c.x - a.x, c.y - a.y);
    w.distance += d;
    pins.add(t, kDt, v, d);
    const bool close = b.sonar() < 0.03;
    w.manoeuvres += close && !was;
    was = close;
  }
  w.pinned_s = pins.pinned_seconds();
  return w;
}

}  // namespace

TEST(BodyWall, HeadingIntoTheWallAtAnyAngleNeverPins) {
  // The worst case: the controller insists on a heading 30-80 degrees into the wall. The robot
  // must slide off along the wall or back away; it must never stand still.
  const body::BodyConfig cfg;
  auto ode = body::make_body("ode", cfg);
  for (double deg : {30.0, 45.0, 55.0, 60.0, 70.0, 80.0}) {
    for (double phi : {0.3, 2.0, 4.4}) {  // where on the wall
      for (double side : {1.0, -1.0}) {
        const double out = phi;  // outward normal direction at the contact
        const double heading = out + side * deg * std::numbers::pi / 180.0;
        // 1 cm from contact, so the heading at contact is the one asked for.
        const double r = cfg.arena_radius - body::kFootprintRadius - 0.01;
        const Pose start{r * std::cos(phi), r * std::sin(phi), body::wrap_2pi(heading)};
        const Walk w = walk(*ode, start, PublishedWalk(1, heading, true), 20.0);
        EXPECT_EQ(w.pinned_s, 0.0) << deg << " deg, phi " << phi << ", side " << side;
        EXPECT_GT(w.distance, 1.5) << deg << " deg, phi " << phi << ", side " << side;  // 4 m commanded
      }
    }
  }
}

TEST(BodyWall, LongRandomWalksNeverPinAndCoverTheKinematicDistance) {
  const body::BodyConfig cfg;
  auto ode = body::make_body("ode", cfg);
  auto kin = body::make_body("kinematic", cfg);
  std::mt19937_64 g(5);
  std::uniform_real_distribution<double> u(0, 1);
  double d_ode = 0, d_kin = 0;
  int manoeuvres = 0;
  for (unsigned k = 0; k < 12; ++k) {
    const double r = 0.8 * std::sqrt(u(g)), a = 2 * std::numbers::pi * u(g);
    const Pose start{r * std::cos(a), r * std::sin(a), 2 * std::numbers::pi * u(g)};
    const Walk wo = walk(*ode, start, PublishedWalk(k, start.theta, false), 60.0);
    const Walk wk = walk(*kin, start, PublishedWalk(k, start.theta, false), 60.0);
    EXPECT_EQ(wo.pinned_s, 0.0) << "start " << k;
    d_ode += wo.distance;
    d_kin += wk.distance;
    manoeuvres += wo.manoeuvres;
  }
  EXPECT_GT(manoeuvres, 12);  // the walks met the wall
  EXPECT_NEAR(d_ode / d_kin, 1.0, 0.05);
  RecordProperty("distance_ratio_permille", int(std::lround(1000 * d_ode / d_kin)));
}
