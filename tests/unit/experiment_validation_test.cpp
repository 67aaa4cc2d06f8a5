// The validation studies: Euler's first-order convergence and CVODE's tolerance tracking
// (revreplay accuracy), and the replay analysis on a straight path.
#include <gtest/gtest.h>

#include <algorithm>
#include <numbers>

#include "experiment/accuracy.hpp"
#include "experiment/replay_study.hpp"
#include "test_support.hpp"

using namespace revreplay;

TEST(Accuracy, EulerIsFirstOrderAndCvodeTracksTolerance) {
  const auto rows = io::read_trajectory(test::source("validation/trajectories/smooth_short.csv"));
  experiment::AccuracySpec spec;
  spec.dts = {0.004, 0.002, 0.001, 0.0005};
  spec.rtols = {1e-4, 1e-6, 1e-8};
  const experiment::AccuracyResult r = experiment::run_accuracy(test::preset("reference"), rows, spec, false);
  EXPECT_GE(r.euler_order, 0.8);
  EXPECT_LE(r.euler_order, 1.2);
  EXPECT_GE(r.published_order, 0.8);
  EXPECT_LE(r.published_order, 1.2);
  EXPECT_LT(r.reference_vs_tighter, 1e-7);
  std::vector<double> cv;
  for (const auto& row : r.rows)
    if (row.method == "cvode" && row.value >= 1e-9) cv.push_back(*std::max_element(row.err, row.err + 7));
  ASSERT_EQ(cv.size(), 3u);
  EXPECT_LT(cv[1], cv[0] / 5);  // each 100x tighter rtol: at least 5x smaller error
  EXPECT_LT(cv[2], cv[1] / 5);
  EXPECT_LT(cv[0], 1e-2);
}

TEST(ReplayAnalysis, StraightPathReplaysInReverseAndCompressed) {
  const model::Params p = test::preset("reference", {"numerics.integrator=cvode"});
  const auto rows = experiment::straight_path(p, 1.2, 60.0 * std::numbers::pi / 180.0, 2.0);
  const auto ev = experiment::analyse_path(p, rows, "straight", "base", 1);
  ASSERT_EQ(ev.size(), 1u);
  EXPECT_LE(ev[0].rank_correlation, -0.8);
  EXPECT_GT(ev[0].compression, 5.0);
  EXPECT_GE(ev[0].replayed, 6);
  EXPECT_NEAR(ev[0].path_length, 1.2, 0.01);
  // Without replay there is no replay event to analyse.
  model::Params off = p;
  off.replay = false;
  EXPECT_TRUE(experiment::analyse_path(off, rows, "straight", "off", 1).empty());
}
