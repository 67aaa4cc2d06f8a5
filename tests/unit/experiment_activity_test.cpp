// run --record-activity: pose, place-cell rates and action population vector every interval,
// through every phase, without changing the experiment (published loop, plain Euler) or within
// the solver tolerance (CVODE); the reverse sweep is in the reward-period samples.
#include <gtest/gtest.h>

#include <cmath>
#include <sstream>

#include "integrate/registry.hpp"
#include "sim/closed_loop.hpp"
#include "test_support.hpp"

using namespace revreplay;

namespace {

struct ActivityLog final : sim::ExperimentObserver {
  double dt;
  explicit ActivityLog(double interval) : dt(interval) {}
  struct Row {
    int trial;
    double t, x, y, angle, magnitude;
    int reward;
    std::array<double, test::kPlace> rates;
  };
  std::vector<Row> rows;
  std::vector<std::pair<double, std::string>> events;
  double activity_interval() const override { return dt; }
  void activity(const sim::ExperimentSpec&, int trial, const sim::ActivitySample& a) override {
    Row r{trial, a.t, a.pose.x, a.pose.y, a.action_angle, a.action_magnitude, a.reward, {}};
    std::copy(a.rates, a.rates + test::kPlace, r.rates.begin());
    rows.push_back(r);
  }
  void event(const sim::ExperimentSpec&, int, double t, const std::string& name) override { events.emplace_back(t, name); }
  double first(const std::string& name) const {
    for (const auto& [t, n] : events)
      if (n == name) return t;
    return -1;
  }
};

sim::ExperimentSpec spec3() {
  sim::ExperimentSpec s;
  s.seed = 11;
  s.trials = 3;
  return s;
}

void expect_same(const sim::ExperimentResult& a, const sim::ExperimentResult& b) {
  ASSERT_EQ(a.trials.size(), b.trials.size());
  for (std::size_t i = 0; i < a.trials.size(); ++i) {
    EXPECT_EQ(a.trials[i].time_to_goal, b.trials[i].time_to_goal) << "trial " << i + 1;
    EXPECT_EQ(a.trials[i].mean_action_magnitude, b.trials[i].mean_action_magnitude) << "trial " << i + 1;
  }
  EXPECT_EQ(a.W_final, b.W_final);
}

// Checks the samples: on the grid, every phase, the replay injection lights the cells.
void expect_activity(const ActivityLog& log, const sim::ExperimentResult& r, double tolerance_t) {
  ASSERT_FALSE(log.rows.empty());
  for (std::size_t i = 1; i < log.rows.size(); ++i) ASSERT_GT(log.rows[i].t, log.rows[i - 1].t) << "row " << i;
  // One sample per interval over the whole experiment.
  EXPECT_NEAR(double(log.rows.size()), r.simulated_seconds / log.dt, 2.0 + r.simulated_seconds / log.dt * 0.02);
  bool explore = false, reward = false, replay_lit = false;
  const double t_inj = log.first("replay_injection_start");
  ASSERT_GT(t_inj, 0);
  for (const auto& row : log.rows) {
    EXPECT_NEAR(row.t / log.dt, std::round(row.t / log.dt), tolerance_t / log.dt);
    explore = explore || row.reward == 0;
    reward = reward || row.reward == 1;
    double sum = 0;
    for (double x : row.rates) {
      ASSERT_TRUE(std::isfinite(x));
      ASSERT_GE(x, 0);
      sum += x;
    }
    if (row.reward == 1 && row.t > t_inj && row.t < t_inj + 0.3 && sum > 0) replay_lit = true;
    EXPECT_GE(row.magnitude, 0);
    EXPECT_GE(row.angle, 0);
    EXPECT_LT(row.angle, 2 * M_PI);
  }
  EXPECT_TRUE(explore);
  EXPECT_TRUE(reward);
  EXPECT_TRUE(replay_lit) << "no place cell fires after the replay injection";
}

}  // namespace

TEST(Activity, PublishedLoopRecordsEveryPhaseWithoutChangingTheExperiment) {
  const model::Params p = test::preset("reference", {"body.model=kinematic", "numerics.integrator=euler"});
  const sim::ExperimentResult plain = sim::run_experiment(p, spec3());
  ActivityLog log(0.02);
  const sim::ExperimentResult rec = sim::run_experiment(p, spec3(), &log);
  expect_same(plain, rec);
  // The published loop samples the iteration that reaches each sample time: within one iteration.
  expect_activity(log, rec, p.robot_time_per_iteration);
  // While the robot stands at the goal its pose is the arrival pose.
  const double t_goal = log.first("goal");
  for (const auto& row : log.rows)
    if (row.reward == 1 && row.trial == 1) {
      EXPECT_LT(std::max(std::fabs(row.x - p.goal_x), std::fabs(row.y - p.goal_y)), p.goal_half_width + 1e-9);
      EXPECT_GE(row.t, t_goal);
    }
}

TEST(Activity, PlainEulerIsBitIdenticalAndCvodeWithinTolerance) {
  for (const char* integ : {"numerics.euler_scheme=plain", "numerics.integrator=cvode"}) {
    SCOPED_TRACE(integ);
    std::vector<std::string> o{"body.model=kinematic", integ};
    if (std::string(integ).find("plain") != std::string::npos) o.push_back("numerics.integrator=euler");
    const model::Params p = test::preset("reference", o);
    const sim::ExperimentResult plain = sim::run_experiment(p, spec3());
    ActivityLog log(0.01);
    const sim::ExperimentResult rec = sim::run_experiment(p, spec3(), &log);
    if (p.integrator == integrate::registry().index_of("euler")) {
      expect_same(plain, rec);
    } else {
      ASSERT_EQ(plain.trials.size(), rec.trials.size());
      for (std::size_t i = 0; i < rec.trials.size(); ++i) {
        EXPECT_EQ(plain.trials[i].timed_out, rec.trials[i].timed_out);
        EXPECT_EQ(plain.trials[i].wall_hits, rec.trials[i].wall_hits);
        EXPECT_NEAR(plain.trials[i].time_to_goal, rec.trials[i].time_to_goal, 1e-4 * plain.trials[i].time_to_goal);
      }
    }
    expect_activity(log, rec, 1e-9);
  }
}

TEST(Activity, CliWritesFilesAndRefusesBadOptions) {
  test::TempDir tmp;
  const std::string out = tmp.str("r");
  ASSERT_EQ(test::run_cli("run --experiments 2 --trials 2 --body kinematic --integrator euler --quiet --record-activity "
                          "--activity-dt 0.05 --out " + out),
            0);
  const std::string a = test::slurp(out + "/activity/exp_00001.csv");
  std::istringstream in(a);
  std::string header, line;
  std::getline(in, header);
  EXPECT_EQ(header.rfind("trial,t,x,y,theta,reward,action_angle,action_magnitude,r0,r1,", 0), 0u);
  EXPECT_NE(header.find(",r99"), std::string::npos);
  int n = 0;
  while (std::getline(in, line)) {
    ++n;
    EXPECT_EQ(std::count(line.begin(), line.end(), ','), 107) << line.substr(0, 80);
  }
  EXPECT_GT(n, 10);
  EXPECT_NE(test::slurp(out + "/activity/exp_00000_events.csv").find("replay_injection_start"), std::string::npos);
  const std::string cells = test::slurp(out + "/activity/cells.csv");
  EXPECT_EQ(cells.rfind("cell,x,y\n0,-0.9,0.9\n", 0), 0u) << cells.substr(0, 40);
  EXPECT_NE(test::slurp(out + "/manifest.json").find("\"activity/\""), std::string::npos);
  // Recording leaves trials.csv as it is without recording (the published loop).
  ASSERT_EQ(test::run_cli("run --experiments 2 --trials 2 --body kinematic --integrator euler --quiet --out " + tmp.str("n")), 0);
  EXPECT_EQ(test::slurp(out + "/trials.csv"), test::slurp(tmp.str("n") + "/trials.csv"));
  for (const char* bad : {"--record-activity --format xml", "--format csv", "--activity-dt 0.01",
                          "--record-activity --activity-dt 0", "--record-activity --activity-dt nan",
                          "--record-activity --activity-dt -1", "--record-activity --activity-dt 1e9"}) {
    SCOPED_TRACE(bad);
    std::string err;
    EXPECT_EQ(test::run_cli(std::string("run --experiments 1 --trials 1 --quiet ") + bad + " --out " + tmp.str("bad"), &err), 2);
    EXPECT_NE(err.find(std::string(bad).find("format") != std::string::npos ? "--format" : "--activity-dt"), std::string::npos) << err;
    EXPECT_FALSE(std::filesystem::exists(tmp.str("bad"))) << "a refused run wrote its --out";
  }
}
