// The continuous engines on a path with every kind of event: exploration, a wall hit (the
// published frozen wall flow), a goal visit with replay, and a pose jump to a new start.
// CVODE integrates only the active set (closed-form silent columns); plain Euler integrates the
// full state. They must converge to the same solution; the jump must cut the pose exactly.
#include <gtest/gtest.h>

#include <cmath>

#include "sim/pose_source.hpp"
#include "test_support.hpp"

using namespace revreplay;
using test::kAction;
using test::kPlace;
using test::kSyn;

namespace {

// 3 s towards the west wall, a 2.5 s wall manoeuvre (rows of -1 while backing up and turning),
// 2 s of exploration, 2 s at rest with reward +1, a jump to (0.5, -0.4), then 1.5 s more.
std::vector<sim::TrajectoryRow> eventful_path() {
  std::vector<sim::TrajectoryRow> rows;
  double t = 0, x = -0.3, y = 0.1, th = 3.0;
  auto row = [&](int r) {
    rows.push_back({t, x, y, std::fmod(th + 8 * M_PI, 2 * M_PI), r});
    t = std::round((t + 0.01) * 100) / 100;
  };
  auto drive = [&](double secs, double v, double w, int r) {
    for (int k = 0; k < int(std::lround(secs / 0.01)); ++k) {
      row(r);
      x += v * std::cos(th) * 0.01;
      y += v * std::sin(th) * 0.01;
      th += w * 0.01;
    }
  };
  drive(3.0, 0.2, 0.1, 0);
  drive(1.0, -0.1, 0.0, -1);
  drive(1.5, 0.0, 2.0, -1);
  drive(2.0, 0.2, -0.3, 0);
  drive(2.0, 0.0, 0.0, 1);
  x = 0.5;
  y = -0.4;
  th = 1.0;
  drive(1.5, 0.2, 0.2, 0);
  return rows;
}

struct Final {
  std::vector<double> W, e;
  sim::TraceResult res;
  test::MemorySink sink;
};

Final run(const std::vector<std::string>& overrides, const std::vector<sim::TrajectoryRow>& rows) {
  const model::Params p = test::preset("reference", overrides);
  const model::Network net(p);
  const std::vector<double> W0 = sim::random_weights(net, 5);
  Final f;
  sim::TraceSpec spec;
  spec.sample_dt = 0.01;
  f.res = sim::run_trace(net, rows, W0.data(), spec, f.sink);
  f.W = f.res.W_final;
  f.e = f.res.e_final;
  return f;
}

}  // namespace

TEST(PoseJumps, PathIsCutAtTheJump) {
  const auto rows = eventful_path();
  const model::Params p = test::preset("reference");
  const sim::TrajectoryPath tp = sim::trajectory_path(p, rows);
  ASSERT_EQ(tp.jumps.size(), 1u);
  const std::size_t k = tp.jumps[0];
  EXPECT_NEAR(rows[k].x, 0.5, 1e-12);
  // Right-continuous: the new pose from the jump row on; before it, the last motion continued.
  const body::Pose at = tp.path.pose_at(rows[k].t);
  EXPECT_NEAR(at.x, rows[k].x, 1e-12);
  EXPECT_NEAR(at.y, rows[k].y, 1e-12);
  const body::Pose before = tp.path.pose_at(rows[k].t - 1e-6);
  EXPECT_NEAR(before.x, rows[k - 1].x, 1e-6);
  EXPECT_NEAR(before.y, rows[k - 1].y, 1e-6);
  // Ordinary 10 ms rows at 0.2 m/s and turns up to 2 rad/s are not jumps.
  std::vector<sim::TrajectoryRow> smooth(rows.begin(), rows.begin() + std::ptrdiff_t(k));
  EXPECT_TRUE(sim::trajectory_path(p, smooth).jumps.empty());
}

TEST(PoseJumps, ContinuousTraceRestartsAtTheJumpWithTheNewPlaceInput) {
  const auto rows = eventful_path();
  const Final f = run({"numerics.integrator=cvode"}, rows);
  EXPECT_EQ(f.res.pose_jumps, 1);
  const model::Network net(test::preset("reference"));
  const std::size_t k = sim::trajectory_path(net.params(), rows).jumps[0];
  // The sample at the jump row records the place input of the new pose.
  std::size_t s = 0;
  while (std::fabs(f.sink.rates.t[s] - rows[k].t) > 1e-9) ++s;
  double P[kPlace];
  net.place_input(rows[k].x, rows[k].y, P);
  for (int j = 0; j < kPlace; ++j) EXPECT_NEAR(f.sink.place[s][std::size_t(j)], P[j], 1e-9 * 50) << j;
}

TEST(ActiveSet, FullStateEulerConvergesToTheActiveSetThroughWallGoalAndJump) {
  // CVODE (closed-form silent columns, closed-form wall flow) against plain Euler on the full
  // state: Euler's error must halve with dt (first order), so both converge to one solution.
  // Measured at dt = 1e-4: 2.2e-4 on the weight change, 8e-5 on e, 0.07 Hz on the rates.
  const auto rows = eventful_path();
  const Final cv = run({"numerics.integrator=cvode", "numerics.rtol=1e-9", "numerics.atol=1e-11"}, rows);
  const model::Network net(test::preset("reference"));
  const std::vector<double> W0 = sim::random_weights(net, 5);
  double err_dw[2], err_e[2], err_x[2];
  for (int r = 0; r < 2; ++r) {
    const Final eu = run({"numerics.integrator=euler", "numerics.euler_scheme=plain",
                          r == 0 ? "numerics.dt=2e-4" : "numerics.dt=1e-4"}, rows);
    std::vector<double> dcv(kSyn), deu(kSyn);
    for (int n = 0; n < kSyn; ++n) {
      dcv[n] = cv.W[n] - W0[n];
      deu[n] = eu.W[n] - W0[n];
    }
    err_dw[r] = test::rel_l2(deu, dcv);  // the learning of the wall and the goal visit
    err_e[r] = test::rel_l2(eu.e, cv.e);  // the eligibility after the jump
    double m = 0;
    for (std::size_t k = 0; k < std::min(cv.sink.rates.x.size(), eu.sink.rates.x.size()); ++k)
      for (int j = 0; j < kPlace; ++j) m = std::max(m, std::fabs(cv.sink.rates.x[k][std::size_t(j)] - eu.sink.rates.x[k][std::size_t(j)]));
    err_x[r] = m;  // Hz, on rates up to 100 Hz during the replay
  }
  EXPECT_LT(err_dw[1], 5e-4);
  EXPECT_LT(err_e[1], 2e-4);
  EXPECT_LT(err_x[1], 0.2);
  for (const double* e : {err_dw, err_e, err_x}) {
    EXPECT_GT(e[0] / e[1], 1.7);
    EXPECT_LT(e[0] / e[1], 2.3);
  }
  // W stays on the feasible set.
  for (int j = 0; j < kPlace; ++j) {
    double n2 = 0;
    for (int i = 0; i < kAction; ++i) {
      ASSERT_GE(cv.W[std::size_t(j * kAction + i)], 0.0);
      n2 += cv.W[std::size_t(j * kAction + i)] * cv.W[std::size_t(j * kAction + i)];
    }
    EXPECT_NEAR(n2, 1.0, 1e-6) << j;
  }
}

TEST(ActiveSet, IntegratesAFractionOfTheState) {
  const Final cv = run({"numerics.integrator=cvode"}, eventful_path());
  const double mean = cv.res.stats.state_seconds / cv.res.stats.seconds;
  EXPECT_GT(mean, 400);   // at least the place-cell block
  EXPECT_LT(mean, 1500);  // the full state is 7,600 (exploration) and 14,800 (reward)
  EXPECT_GT(cv.res.stats.entries, 0);
  EXPECT_GT(cv.res.stats.closed_form_clips, 0);  // the wall flow and the silent columns of the reward
}
