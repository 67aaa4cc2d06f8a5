// Replay mechanisms (model/replay/): the plans each one makes on a known path, the path both
// engines record, the segments the engines inject and stop at, none = the non-replay model and
// reverse = the default to the bit, the shuffle's own seeded stream, and the parameter checks.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>

#include "common/errors.hpp"
#include "model/replay/mechanism.hpp"
#include "sim/closed_loop.hpp"
#include "sim/continuous_engine.hpp"
#include "sim/published_engine.hpp"
#include "sim/rng.hpp"
#include "test_support.hpp"

using namespace revreplay;
using test::kPlace;
namespace replay = model::replay;

namespace {

// A path along row 4 (y = 0.1) from x = -0.9 to 0.9 at 0.2 m/s: cells 40, 41, ..., 49.
constexpr double kPathEnd = 9.0;
const std::vector<int> kRowCells = {40, 41, 42, 43, 44, 45, 46, 47, 48, 49};

body::Pose row_pose(double t) { return {-0.9 + 0.2 * std::min(t, kPathEnd), 0.1, 0.0}; }

sim::HermitePath row_path() {
  std::vector<double> t, x, y, th;
  for (int k = 0; k <= 900; ++k) {
    const body::Pose q = row_pose(0.01 * k);
    t.push_back(0.01 * k);
    x.push_back(q.x);
    y.push_back(q.y);
    th.push_back(q.theta);
  }
  return sim::HermitePath::from_samples(t, x, y, th);
}

replay::Path path_of(const std::vector<int>& cells) {
  replay::Path path;
  for (int c : cells) path.visit(c);
  return path;
}

std::vector<int> cells_of(const replay::Plan& plan) {
  std::vector<int> out;
  for (int i = 0; i < plan.size(); ++i) out.push_back(plan[i].cell);
  return out;
}

std::vector<int> cells_of(const replay::Path& path) {
  std::vector<int> out;
  for (int i = 0; i < path.size(); ++i) out.push_back(path[i]);
  return out;
}

// One row of a trajectory on the published engine; which injection events it logged.
struct RowEvents {
  bool injection_start = false, injection_end = false;
};
RowEvents published_row(sim::PublishedEngine& eng, double t, const body::Pose& q, int reward) {
  eng.row(t, q.x, q.y, q.theta, reward);
  RowEvents ev;
  for (const sim::EngineEvent& e : eng.events()) {
    ev.injection_start = ev.injection_start || e.name == "replay_injection_start";
    ev.injection_end = ev.injection_end || e.name == "replay_injection_end";
  }
  eng.events().clear();
  return ev;
}

replay::Plan plan_of(const std::string& mechanism, const replay::Path& path, replay::Draws* draws = nullptr,
                     const std::vector<std::string>& more = {}) {
  std::vector<std::string> o = {"replay.mechanism=" + mechanism};
  o.insert(o.end(), more.begin(), more.end());
  const model::Params p = test::preset("reference", o);
  replay::Plan plan;
  replay::mechanism(p).plan(p, path, draws, plan);
  return plan;
}

std::vector<int> shuffled_cells(std::uint64_t seed, const replay::Path& path) {
  sim::ReplayDraws draws(sim::Rng(seed, {23}));
  return cells_of(plan_of("shuffled", path, &draws));
}

std::string error_of(const std::vector<std::string>& overrides) { return test::reference_error(overrides); }

sim::ExperimentResult experiment(const std::string& preset, std::vector<std::string> o, int index, int trials) {
  o.push_back("body.model=kinematic");
  sim::ExperimentSpec spec;
  spec.index = index;
  spec.seed = 5;
  spec.trials = trials;
  return sim::run_experiment(test::preset(preset, o), spec);
}

}  // namespace

TEST(ReplayMechanism, TheFourAreRegisteredInTheChoiceOrder) {
  EXPECT_EQ(replay::names(), (std::vector<std::string>{"reverse", "forward", "shuffled", "none"}));
  const model::Params d = model::default_params();
  EXPECT_EQ(replay::names()[std::size_t(d.replay_mechanism)], "reverse");
  EXPECT_TRUE(replay::replay_on(d));
  EXPECT_FALSE(replay::replay_on(test::preset("reference", {"replay.mechanism=none"})));
  EXPECT_FALSE(replay::replay_on(test::preset("reference", {"replay.enabled=false", "replay.mechanism=forward"})));
}

TEST(ReplayMechanism, PathDropsConsecutiveDuplicatesAndKeepsTheLastVisits) {
  replay::Path path = path_of({5, 5, 6, 6, 6, 5, 7, 7});
  EXPECT_EQ(cells_of(path), (std::vector<int>{5, 6, 5, 7}));
  for (int k = 0; k < 250; ++k) path.visit(k % 100);
  ASSERT_EQ(path.size(), replay::Path::kCapacity);
  EXPECT_EQ(path[0], 50);  // visits 150..249 are kept: cells 50..99, 0..49
  EXPECT_EQ(path.back(), 49);
  path.clear();
  EXPECT_EQ(path.size(), 0);
}

TEST(ReplayMechanism, ReverseInjectsTheLastExplorationPoseOnce) {
  const replay::Plan plan = plan_of("reverse", path_of(kRowCells));
  ASSERT_EQ(plan.size(), 1);
  EXPECT_EQ(plan[0].cell, replay::kOnsetPose);
  EXPECT_EQ(plan[0].start, 1.0);
  EXPECT_EQ(plan[0].length, 0.1);
  EXPECT_TRUE(plan_of("none", path_of(kRowCells)).empty());
}

TEST(ReplayMechanism, ForwardInjectsTheLastVisitsInVisitOrderBackToBack) {
  const replay::Plan plan = plan_of("forward", path_of(kRowCells));
  EXPECT_EQ(cells_of(plan), (std::vector<int>{42, 43, 44, 45, 46, 47, 48, 49}));  // replay.cells = 8, goal last
  for (int i = 0; i < plan.size(); ++i) {
    EXPECT_NEAR(plan[i].start, 1.0 + 0.01 * i, 1e-12);
    EXPECT_EQ(plan[i].length, 0.01);
    if (i > 0) {
      EXPECT_EQ(plan[i].start, plan[i - 1].start + plan[i - 1].length);  // no gap, no overlap
    }
  }
  // A path shorter than replay.cells is replayed whole; an empty one not at all.
  EXPECT_EQ(cells_of(plan_of("forward", path_of({12, 13, 23}))), (std::vector<int>{12, 13, 23}));
  EXPECT_TRUE(plan_of("forward", replay::Path{}).empty());
  // replay.cells and replay.cell_duration set the content and the tempo.
  const replay::Plan three = plan_of("forward", path_of(kRowCells), nullptr, {"replay.cells=3", "replay.cell_duration=0.05"});
  EXPECT_EQ(cells_of(three), (std::vector<int>{47, 48, 49}));
  EXPECT_NEAR(three[2].start + three[2].length, 1.15, 1e-12);
}

TEST(ReplayMechanism, ShuffledIsTheSameCellsInAnotherOrderDeterministicPerSeed) {
  const replay::Path path = path_of(kRowCells);
  const std::vector<int> forward = cells_of(plan_of("forward", path));
  const std::vector<int> a = shuffled_cells(1, path);
  EXPECT_EQ(a, shuffled_cells(1, path)) << "the same seed gives the same order";
  EXPECT_NE(a, forward);
  std::vector<int> sa = a, sf = forward;
  std::sort(sa.begin(), sa.end());
  std::sort(sf.begin(), sf.end());
  EXPECT_EQ(sa, sf) << "the same cells";
  int differ = 0;
  for (std::uint64_t seed = 2; seed <= 6; ++seed) differ += shuffled_cells(seed, path) != a;
  EXPECT_EQ(differ, 5) << "other seeds, other orders";
  // The same tempo as forward.
  sim::ReplayDraws draws(sim::Rng(1, {23}));
  const replay::Plan sp = plan_of("shuffled", path, &draws), fp = plan_of("forward", path);
  ASSERT_EQ(sp.size(), fp.size());
  for (int i = 0; i < sp.size(); ++i) {
    EXPECT_EQ(sp[i].start, fp[i].start);
    EXPECT_EQ(sp[i].length, fp[i].length);
  }
  EXPECT_THROW(plan_of("shuffled", path), std::logic_error) << "no stream: refused, not a fixed order";
}

TEST(ReplayMechanism, ThePublishedStepperRecordsThePathAndInjectsOneCellPerIteration) {
  const model::Params p = test::preset("reference", {"numerics.integrator=euler", "replay.mechanism=forward"});
  const model::Network net(p);
  const std::vector<double> W0 = sim::random_weights(net, 3);
  sim::PublishedEngine eng(net, W0.data());
  for (int k = 0; k <= 900; ++k) published_row(eng, 0.01 * k, row_pose(0.01 * k), 0);
  EXPECT_EQ(cells_of(eng.protocol().path()), kRowCells);
  // Reward iterations n = 1, 2, ...: the counter t_r = n dt; cell i of the plan is injected on
  // iteration 100 + i, the first iteration with t_r in its segment.
  const body::Pose g = row_pose(kPathEnd);
  std::vector<int> injected;
  int start = -1, end = -1;
  for (int n = 1; n <= 200; ++n) {
    std::array<double, kPlace> before;
    const double* I = eng.stepper().I();
    std::copy(I, I + kPlace, before.begin());
    const RowEvents ev = published_row(eng, kPathEnd + 0.01 * n, g, 1);
    if (ev.injection_start) start = n;
    if (ev.injection_end) end = n;
    if (start > 0 && end < 0) {  // the cell whose current jumps most is the injected one
      int best = 0;
      for (int j = 1; j < kPlace; ++j)
        if (I[j] - before[j] > I[best] - before[best]) best = j;
      injected.push_back(best);
    }
  }
  EXPECT_EQ(start, 100);
  EXPECT_EQ(end, 108);
  EXPECT_EQ(injected, cells_of(eng.protocol().plan()));
  EXPECT_EQ(injected, (std::vector<int>{42, 43, 44, 45, 46, 47, 48, 49}));
  EXPECT_EQ(eng.protocol().path().size(), 0) << "the end of the reward period resets psi and the path";
}

TEST(ReplayMechanism, TheContinuousEngineStopsAtEverySegmentEdge) {
  const sim::HermitePath poses = row_path();
  for (const char* integ : {"cvode", "euler"}) {
    const model::Params p = test::preset(
        "reference", {std::string("numerics.integrator=") + integ, "numerics.euler_scheme=plain", "numerics.dt=0.001",
                      "replay.mechanism=forward"});
    const model::Network net(p);
    const std::vector<double> W0 = sim::random_weights(net, 3);
    const auto owner = sim::make_continuous_engine(net, W0.data(), poses);
    sim::ContinuousEngine& eng = *owner;
    eng.start(0.0);
    eng.advance(kPathEnd, kPathEnd);
    EXPECT_EQ(cells_of(eng.replay_path()), kRowCells) << integ;
    eng.begin_reward();
    const replay::Plan& plan = eng.replay_plan();
    ASSERT_EQ(cells_of(plan), (std::vector<int>{42, 43, 44, 45, 46, 47, 48, 49})) << integ;
    // Every internal stop, with the cell whose current rose most since the previous stop.
    const double t_end = kPathEnd + p.reward_duration;
    std::vector<double> stops;
    std::vector<int> rising;
    std::array<double, kPlace> before;
    std::copy(eng.state(), eng.state() + kPlace, before.begin());
    while (eng.phase() == sim::Phase::goal) {
      if (eng.advance(t_end, t_end) != sim::ContinuousEngine::Stop::internal) continue;
      stops.push_back(eng.t());
      int best = 0;
      for (int j = 1; j < kPlace; ++j)
        if (eng.state()[j] - before[j] > eng.state()[best] - before[best]) best = j;
      rising.push_back(best);
      std::copy(eng.state(), eng.state() + kPlace, before.begin());
    }
    // The stops: the first start, every edge between two cells, the last end, the reset.
    ASSERT_EQ(stops.size(), std::size_t(plan.size()) + 2) << integ;
    for (int i = 0; i <= plan.size(); ++i) EXPECT_NEAR(stops[std::size_t(i)], kPathEnd + 1.0 + 0.01 * i, 1e-9) << integ;
    EXPECT_NEAR(stops.back(), t_end, 1e-9);
    // Over each segment (between stops i and i + 1) its own cell's current rose most.
    EXPECT_EQ(std::vector<int>(rising.begin() + 1, rising.end() - 1), cells_of(plan)) << integ;
    std::vector<std::string> names;
    for (const auto& e : eng.events())
      if (e.name.rfind("replay_", 0) == 0) names.push_back(e.name);
    EXPECT_EQ(names, (std::vector<std::string>{"replay_injection_start", "replay_injection_end"})) << integ;
  }
}

TEST(ReplayMechanism, ForwardUnderCvodeAgreesWithFinePlainEuler) {
  const sim::HermitePath poses = row_path();
  auto run = [&](const std::vector<std::string>& numerics) {
    std::vector<std::string> o = numerics;
    o.push_back("replay.mechanism=forward");
    const model::Params p = test::preset("reference", o);
    const model::Network net(p);
    const std::vector<double> W0 = sim::random_weights(net, 3);
    const auto owner = sim::make_continuous_engine(net, W0.data(), poses);
    sim::ContinuousEngine& eng = *owner;
    eng.start(0.0);
    eng.advance(kPathEnd, kPathEnd);
    eng.begin_reward();
    std::vector<std::array<double, kPlace>> rates;
    for (int k = 1; k <= 40; ++k) {  // every 5 ms through the injections and the sweep after them
      const double t = kPathEnd + 0.98 + 0.005 * k;
      while (eng.t() < t - 1e-12) eng.advance(t, kPathEnd + p.reward_duration);
      const sim::Observation& obs = eng.observe();
      rates.emplace_back();
      std::copy(obs.x, obs.x + kPlace, rates.back().begin());
    }
    return rates;
  };
  const auto cv = run({"numerics.integrator=cvode", "numerics.rtol=1e-8", "numerics.atol=1e-10"});
  const auto eu = run({"numerics.integrator=euler", "numerics.euler_scheme=plain", "numerics.dt=1e-4"});
  double top = 0, diff = 0;
  for (std::size_t k = 0; k < cv.size(); ++k)
    for (int j = 0; j < kPlace; ++j) {
      ASSERT_TRUE(std::isfinite(cv[k][std::size_t(j)]));
      top = std::max(top, cv[k][std::size_t(j)]);
      diff = std::max(diff, std::fabs(cv[k][std::size_t(j)] - eu[k][std::size_t(j)]));
    }
  EXPECT_GT(top, 5.0) << "the injected cells fire";
  // Measured 0.08 Hz of 54 Hz (Euler's first-order error at dt = 1e-4).
  EXPECT_LT(diff, 0.01 * top) << "max rate difference " << diff << " Hz of " << top;
}

TEST(ReplayMechanism, NoneIsTheNonReplayModelToTheBit) {
  // The published loop, the default engine's CVODE loop, and the paper preset (whose non-replay
  // model also drops lambda and the supervised rule).
  const std::vector<std::pair<std::string, std::vector<std::string>>> cases = {
      {"reference", {"numerics.integrator=euler", "learn.tau_e=0.04", "learn.eta=1"}},
      {"reference", {"numerics.integrator=cvode", "learn.tau_e=0.04", "learn.eta=1"}},
      {"paper", {"numerics.integrator=cvode"}}};
  for (const auto& [preset, o] : cases) {
    auto none = o, off = o;
    none.push_back("replay.mechanism=none");
    off.push_back("replay.enabled=false");
    const bool published = o[0] == "numerics.integrator=euler";
    for (int k = 0; k < (published ? 3 : 1); ++k) {
      const sim::ExperimentResult a = experiment(preset, none, k, published ? 6 : 3);
      const sim::ExperimentResult b = experiment(preset, off, k, published ? 6 : 3);
      SCOPED_TRACE(preset + " " + o[0] + " experiment " + std::to_string(k));
      test::expect_same_experiment(a, b);
      for (const auto& t : a.trials) EXPECT_EQ(t.replays, 0);
    }
  }
}

TEST(ReplayMechanism, ReverseIsTheDefaultToTheBit) {
  for (const char* integ : {"numerics.integrator=euler", "numerics.integrator=cvode"}) {
    SCOPED_TRACE(integ);
    const sim::ExperimentResult a = experiment("reference", {integ, "replay.mechanism=reverse"}, 1, 4);
    const sim::ExperimentResult b = experiment("reference", {integ}, 1, 4);
    test::expect_same_experiment(a, b);
  }
  // The published window: reward iterations 100-109 (docs/model.md §N3).
  const model::Params p = test::preset("reference", {"numerics.integrator=euler"});
  const model::Network net(p);
  const std::vector<double> W0 = sim::random_weights(net, 3);
  sim::PublishedEngine eng(net, W0.data());
  for (int k = 0; k < 300; ++k) published_row(eng, 0.01 * k, {row_pose(0.01 * k).x, 0.1, 0.0}, 0);
  int start = -1, end = -1;
  for (int n = 1; n <= 200; ++n) {
    const RowEvents ev = published_row(eng, 3.0 + 0.01 * n, {row_pose(3.0).x, 0.1, 0.0}, 1);
    if (ev.injection_start) start = n;
    if (ev.injection_end) end = n;
  }
  EXPECT_EQ(start, 100);
  EXPECT_EQ(end, 110);
}

TEST(ReplayMechanism, TheShuffleDrawsFromItsOwnStream) {
  // Without learning and with everything but the weights reset between trials, what the network
  // does in a trial cannot depend on what was replayed before it: the trials of forward,
  // shuffled and none are then identical if and only if the shuffle takes no decision or start
  // draws.
  const std::vector<std::string> o = {"numerics.integrator=euler", "learn.eta=0", "learn.weight_norm=l1_initial",
                                      "trial.reset=all", "trial.timeout=40"};
  auto with = [&](const char* m) {
    auto v = o;
    v.push_back(std::string("replay.mechanism=") + m);
    return experiment("reference", v, 2, 6);
  };
  const sim::ExperimentResult f = with("forward"), s = with("shuffled"), n = with("none");
  int goals = 0;
  for (const auto& t : f.trials) goals += !t.timed_out;
  ASSERT_GE(goals, 2) << "the test needs goal visits (replays)";
  ASSERT_EQ(f.trials.size(), s.trials.size());
  for (std::size_t k = 0; k < f.trials.size(); ++k) {
    EXPECT_EQ(f.trials[k].time_to_goal, s.trials[k].time_to_goal) << "trial " << k + 1;
    EXPECT_EQ(n.trials[k].time_to_goal, s.trials[k].time_to_goal) << "trial " << k + 1;
    EXPECT_EQ(f.trials[k].random_walk_fraction, s.trials[k].random_walk_fraction);
  }
}

TEST(ReplayMechanism, ShuffledRunsAreTheSameForOneAndTwoThreads) {
  test::TempDir tmp;
  const std::string common =
      " --experiments 3 --trials 4 --quiet --body kinematic --integrator euler --set replay.mechanism=shuffled --seed ";
  ASSERT_EQ(test::run_cli("run --out " + tmp.str("a") + " --threads 1" + common + "9"), 0);
  ASSERT_EQ(test::run_cli("run --out " + tmp.str("b") + " --threads 2" + common + "9"), 0);
  ASSERT_EQ(test::run_cli("run --out " + tmp.str("c") + " --threads 1" + common + "10"), 0);
  const std::string a = test::slurp(tmp.str("a/trials.csv"));
  EXPECT_FALSE(a.empty());
  EXPECT_EQ(a, test::slurp(tmp.str("b/trials.csv")));
  EXPECT_NE(a, test::slurp(tmp.str("c/trials.csv")));
}

TEST(ReplayMechanism, BadValuesAreRefusedNamingTheKeys) {
  std::string e = error_of({"replay.mechanism=backward"});
  EXPECT_NE(e.find("replay.mechanism"), std::string::npos) << e;
  EXPECT_NE(e.find("reverse|forward|shuffled|none"), std::string::npos) << e;
  e = error_of({"replay.cells=0"});
  EXPECT_NE(e.find("replay.cells"), std::string::npos) << e;
  EXPECT_NE(e.find("[1, 100]"), std::string::npos) << e;
  EXPECT_NE(error_of({"replay.cells=101"}).find("replay.cells"), std::string::npos);
  e = error_of({"replay.cell_duration=0"});
  EXPECT_NE(e.find("replay.cell_duration"), std::string::npos) << e;
  // The sequence must end within the reward period: 1.9 + 8 x 0.02 s > 2 s.
  e = error_of({"replay.mechanism=forward", "replay.delay=1.9", "replay.cell_duration=0.02"});
  for (const char* key : {"replay.mechanism = forward", "replay.delay", "replay.cells", "replay.cell_duration", "reward.goal_duration"})
    EXPECT_NE(e.find(key), std::string::npos) << key << ": " << e;
  EXPECT_NE(error_of({"replay.mechanism=shuffled", "replay.cells=100", "replay.cell_duration=0.011"}).find("reward.goal_duration"),
            std::string::npos);
  EXPECT_EQ(error_of({"replay.mechanism=forward", "replay.delay=1.9", "replay.cells=10"}), "(accepted)");  // ends at 2 s
  // The published loop shows at most one cell per 10 ms iteration; the continuous model more.
  e = error_of({"replay.mechanism=forward", "numerics.integrator=euler", "replay.cell_duration=0.005"});
  EXPECT_NE(e.find("replay.cell_duration"), std::string::npos) << e;
  EXPECT_NE(e.find("numerics.dt"), std::string::npos) << e;
  EXPECT_EQ(error_of({"replay.mechanism=forward", "numerics.integrator=cvode", "replay.cell_duration=0.005"}), "(accepted)");
  // reverse keeps its own window check.
  e = error_of({"replay.delay=1.95"});
  EXPECT_NE(e.find("replay.delay + replay.duration"), std::string::npos) << e;
}
