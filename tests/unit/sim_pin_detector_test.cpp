// The pinning diagnostic of the closed loop (sim::PinDetector, sim/episode.hpp): the union of the
// 2 s windows in which the robot moved less than 10 % of its commanded distance.
#include <gtest/gtest.h>

#include "sim/episode.hpp"

using namespace revreplay;

namespace {
constexpr double kDt = 0.01;
}  // namespace

TEST(PinDetector, CountsOnlyWindowsWithoutMotion) {
  sim::PinDetector p;
  for (int i = 1; i <= 300; ++i) p.add(i * kDt, kDt, 0.2, 0.002);  // 3 s at full speed
  EXPECT_EQ(p.pinned_seconds(), 0.0);
  bool started = false;
  for (int i = 301; i <= 800; ++i) started = p.add(i * kDt, kDt, 0.2, 1e-5) || started;  // 5 s creeping
  EXPECT_TRUE(started);
  // Pinned from the first window below 10 % (about 1.8 s into the creep, reaching back 2 s).
  EXPECT_NEAR(p.pinned_seconds(), 5.0 + 0.2, 0.05);
  p.reset();
  for (int i = 1; i <= 300; ++i) p.add(i * kDt, kDt, 0.0, 0.0);  // no command: never pinned
  EXPECT_EQ(p.pinned_seconds(), 0.0);
}
