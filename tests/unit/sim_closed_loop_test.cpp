// The embodied task: exact event times, no stepped-over events, learning, determinism.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <numbers>

#include "experiment/runner.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

using namespace revreplay;

namespace {

struct Events final : sim::ExperimentObserver {
  std::vector<std::pair<double, std::string>> ev;
  void event(const sim::ExperimentSpec&, int, double t, const std::string& n) override { ev.emplace_back(t, n); }
  double first(const std::string& n) const {
    for (const auto& [t, m] : ev)
      if (m == n) return t;
    return -1;
  }
};

// A robot that keeps its heading: the random walk always in charge, with zero noise.
std::vector<std::string> straight_walk(double x, double y, double theta) {
  return {"body.model=kinematic", "decision.magnitude_threshold=1000", "walk.noise=0",
          "start.first_x=" + std::to_string(x), "start.first_y=" + std::to_string(y),
          "start.first_theta=" + std::to_string(theta)};
}

}  // namespace

class GoalEventTime : public ::testing::TestWithParam<std::string> {};

TEST_P(GoalEventTime, MatchesTheAnalyticCrossingOnAStraightPath) {
  auto o = straight_walk(0.0, 0.2, std::numbers::pi / 2);
  o.push_back("numerics.integrator=" + GetParam());
  o.push_back("numerics.euler_scheme=plain");
  const model::Params p = test::preset("reference", o);
  sim::ExperimentSpec spec;
  spec.trials = 1;
  Events obs;
  const sim::ExperimentResult r = sim::run_experiment(p, spec, &obs);
  ASSERT_EQ(r.trials.size(), 1u);
  // From y = 0.2 at 0.2 m/s to the goal's lower edge y = 0.55: 1.75 s.
  EXPECT_NEAR(obs.first("goal"), 1.75, 1e-6);
  EXPECT_NEAR(r.trials[0].time_to_goal, 1.75, 1e-6);
  EXPECT_FALSE(r.trials[0].timed_out);
  EXPECT_EQ(r.trials[0].replays, 1);
}

INSTANTIATE_TEST_SUITE_P(Integrators, GoalEventTime, ::testing::Values("cvode", "euler"));

TEST(ClosedLoop, NoEventIsSteppedOverWithLargeSteps) {
  // A diagonal path that cuts the goal square's corner (0.15, 0.55) only 1 mm deep: inside for
  // 1.4 mm of path (7 ms, less than one physics step), with loose tolerances and no step limit.
  const double d = 1e-3;
  auto o = straight_walk(0.15 - 0.5, 0.55 - 0.5 + d, std::numbers::pi / 4);
  o.insert(o.end(), {"numerics.integrator=cvode", "numerics.rtol=1e-3", "numerics.atol=1e-3", "body.physics_dt=0.05"});
  const model::Params p = test::preset("reference", o);
  sim::ExperimentSpec spec;
  spec.trials = 1;
  Events obs;
  const sim::ExperimentResult r = sim::run_experiment(p, spec, &obs);
  // Entry at x = 0.15 - d: 0.5 - d along x at 0.2 cos(45 deg) m/s.
  const double expected = (0.5 - d) / (0.2 * std::cos(std::numbers::pi / 4));
  EXPECT_NEAR(obs.first("goal"), expected, 1e-6);
}

TEST(ClosedLoop, WallEventAtTheSonarThreshold) {
  // Straight at the wall from the centre: the nose (0.15 m ahead) reads 0.03 m at x = 0.82.
  auto o = straight_walk(0.0, -0.3, 0.0);
  o.push_back("numerics.integrator=cvode");
  o.push_back("trial.timeout=6");
  const model::Params p = test::preset("reference", o);
  sim::ExperimentSpec spec;
  spec.trials = 1;
  Events obs;
  sim::run_experiment(p, spec, &obs);
  const double x_hit = std::sqrt(1.0 - 0.09) - 0.03 - 0.15;  // nose on the circle minus 3 cm
  EXPECT_NEAR(obs.first("wall"), x_hit / 0.2, 1e-6);
}

TEST(ClosedLoop, LearnsWithoutReplay) {
  // tau_e = 1 s, eta = 0.01, no replay, 8 experiments: the mean of the last 5 of 20 trials is
  // below 0.6 x the mean of the first 3 (fast engine: kinematic body, published loop).
  const model::Params p = test::preset("reference", {"body.model=kinematic", "numerics.integrator=euler",
                                                     "learn.tau_e=1", "learn.eta=0.01", "replay.enabled=false"});
  double first = 0, last = 0;
  for (int k = 0; k < 8; ++k) {
    sim::ExperimentSpec spec;
    spec.index = k;
    spec.seed = 2024;
    spec.trials = 20;
    const sim::ExperimentResult r = sim::run_experiment(p, spec);
    ASSERT_EQ(r.trials.size(), 20u);
    for (int n = 0; n < 3; ++n) first += r.trials[n].time_to_goal / 3.0;
    for (int n = 15; n < 20; ++n) last += r.trials[n].time_to_goal / 5.0;
    for (const auto& t : r.trials) EXPECT_EQ(t.replays, 0);
  }
  EXPECT_LT(last / 8, 0.6 * first / 8) << "first 3: " << first / 8 << " s, last 5: " << last / 8 << " s";
}

namespace {
std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), {});
}
}  // namespace

class Determinism : public ::testing::TestWithParam<std::string> {};

TEST_P(Determinism, SameSeedSameBytesForOneAndTwoThreads) {
  test::TempDir tmp;
  const std::string common = " --experiments 3 --trials 3 --seed 77 --quiet " + GetParam();
  ASSERT_EQ(test::run_cli("run --out " + tmp.str("a") + " --threads 1" + common), 0);
  ASSERT_EQ(test::run_cli("run --out " + tmp.str("b") + " --threads 2" + common), 0);
  const std::string a = slurp(tmp.str("a/trials.csv")), b = slurp(tmp.str("b/trials.csv"));
  EXPECT_GT(a.size(), 100u);
  EXPECT_EQ(a, b);
  EXPECT_EQ(std::count(a.begin(), a.end(), '\n'), 1 + 3 * 3);
}

INSTANTIATE_TEST_SUITE_P(Engines, Determinism,
                         ::testing::Values("--body kinematic --integrator euler", "--body ode --integrator euler",
                                           "--body kinematic --integrator cvode --set trial.timeout=30"));

TEST(ClosedLoop, TrialsCsvHasTheDocumentedColumns) {
  test::TempDir tmp;
  ASSERT_EQ(test::run_cli("run --out " + tmp.str("o") + " --experiments 1 --trials 2 --body kinematic --integrator euler --quiet"), 0);
  const std::string t = slurp(tmp.str("o/trials.csv"));
  // The columns docs/cli.md documents, written out here (not the writer's own header).
  EXPECT_EQ(t.substr(0, t.find('\n')), "experiment,trial,time_to_goal_s,timed_out,wall_hits,random_walk_fraction,"
                                        "mean_action_magnitude,replays,robot_time_s,pinned_s,goal_x,goal_y,replays_disrupted");
  const std::string m = slurp(tmp.str("o/manifest.json"));
  for (const char* k : {"\"git_revision\"", "\"seed\"", "\"config\"", "\"wall_seconds\""}) EXPECT_NE(m.find(k), std::string::npos) << k;
}
