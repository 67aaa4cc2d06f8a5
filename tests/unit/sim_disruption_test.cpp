// Replay disruption (replay.disruption, replay.disruption_trials; docs/model.md, replay
// disruption): a disrupted goal visit's replay injection does not happen and nothing else in the
// reward period changes; one uniform per visit from its own stream (common random numbers across
// p); the trial range; the record (event replay_disrupted, trial column replays_disrupted); the
// parameter's text form and its refusals.
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "common/errors.hpp"
#include "experiment/trials.hpp"
#include "sim/closed_loop.hpp"
#include "sim/protocol.hpp"
#include "sim/rng.hpp"
#include "test_support.hpp"

using namespace revreplay;
using test::kPlace;  // the default network (tests/unit/test_support.hpp)
using sim::Input;
using sim::Protocol;

namespace {

const std::vector<std::string> kMechanisms = {"reverse", "forward", "shuffled"};

// The engines: the published 10 ms loop, plain Euler and CVODE on the continuous model.
const std::vector<std::vector<std::string>> kEngines = {
    {"numerics.integrator=euler"},
    {"numerics.integrator=euler", "numerics.euler_scheme=plain", "numerics.dt=0.001"},
    {"numerics.integrator=cvode"}};

std::string error_of(const std::vector<std::string>& overrides) { return test::reference_error(overrides); }

// The visits of `n` reward onsets at probability p (trial k = visit k): which were disrupted.
std::vector<bool> disrupted_visits(double p, int n, const std::string& trials = "all", std::uint64_t seed = 11) {
  const model::Params q =
      test::preset("reference", {"replay.disruption=" + std::to_string(p), "replay.disruption_trials=" + trials});
  Protocol pr(q);
  sim::ReplayDraws replay(sim::Rng(seed, {sim::streams::kReplay}));
  sim::ReplayDraws draws(sim::Rng(seed, {sim::streams::kDisruption}));
  pr.set_replay_draws(&replay);
  pr.set_disruption_draws(&draws);
  std::vector<bool> out;
  for (int k = 0; k < n; ++k) {
    pr.set_trial(k + 1);
    for (int c = 40; c < 50; ++c) pr.visit(c);
    pr.begin_reward(10.0 * k);
    out.push_back(pr.disrupted());
    while (pr.phase() == sim::Phase::goal) pr.switch_at(pr.next_switch(10.0 * k));
    pr.reset(10.0 * k + q.reward_duration, "reset");
  }
  EXPECT_EQ(pr.disruptions(), std::count(out.begin(), out.end(), true));
  return out;
}

sim::ExperimentResult closed_loop(std::vector<std::string> o, int index, int trials, sim::ExperimentObserver* obs = nullptr) {
  o.insert(o.begin(), {"body.model=kinematic", "learn.tau_e=0.04", "learn.eta=1"});
  sim::ExperimentSpec spec;
  spec.index = index;
  spec.seed = 5;
  spec.trials = trials;
  return sim::run_experiment(test::preset("reference", o), spec, obs);
}

struct Log final : sim::ExperimentObserver {
  std::map<int, std::map<std::string, int>> count;  // trial -> event -> count
  void event(const sim::ExperimentSpec&, int trial, double, const std::string& n) override { ++count[trial][n]; }
};

const std::vector<sim::TrajectoryRow>& winding() {
  static const auto rows = io::read_trajectory(test::source("validation/trajectories/winding_two_goals.csv"));
  return rows;
}

struct Traced {
  test::MemorySink sink;
  sim::TraceResult res;
};

void trace(const std::vector<std::string>& o, Traced& out) {
  const model::Params p = test::preset("reference", o);
  const model::Network net(p);
  const std::vector<double> W0 = sim::random_weights(net, 3);
  sim::TraceSpec spec;
  spec.sample_dt = 0.01;
  out.res = sim::run_trace(net, winding(), W0.data(), spec, out.sink);
}

double max_rate_diff(const test::MemorySink& a, const test::MemorySink& b) {
  double m = 0;
  for (std::size_t k = 0; k < std::min(a.rates.x.size(), b.rates.x.size()); ++k)
    for (int j = 0; j < kPlace; ++j) m = std::max(m, std::fabs(a.rates.x[k][std::size_t(j)] - b.rates.x[k][std::size_t(j)]));
  return m;
}

int count(const test::MemorySink& s, const std::string& name) {
  int n = 0;
  for (const auto& e : s.events) n += e.second == name;
  return n;
}

}  // namespace

TEST(Disruption, ZeroIsTheDefaultToTheBit) {
  for (const auto& engine : kEngines) {
    SCOPED_TRACE(engine.back());
    const bool published = engine.size() == 1;
    for (int k = 0; k < (published ? 2 : 1); ++k) {
      auto zero = engine;
      zero.insert(zero.end(), {"replay.disruption=0", "replay.disruption_trials=2-3"});
      const sim::ExperimentResult a = closed_loop(engine, k, published ? 6 : 3);
      const sim::ExperimentResult b = closed_loop(zero, k, published ? 6 : 3);
      test::expect_same_experiment(a, b);
      for (std::size_t t = 0; t < a.trials.size(); ++t) {
        EXPECT_EQ(a.trials[t].replays, b.trials[t].replays);
        EXPECT_EQ(b.trials[t].replays_disrupted, 0);
      }
    }
  }
  const model::Params d = model::default_params();
  EXPECT_EQ(d.replay_disruption, 0.0);
  EXPECT_EQ(model::format_value(*model::find_param("replay.disruption_trials"), d), "all");
}

// p = 1 on a prescribed path with two goal visits: every visit disrupted, no injection event, and
// the network is the non-replay model's (reference preset: the rule throughout, lambda = 1 with
// replay off too) on every engine and mechanism, to the bit; at p = 0 it is not.
class DisruptionEngines : public ::testing::TestWithParam<std::tuple<int, std::string>> {};

TEST_P(DisruptionEngines, OneBlocksEveryInjectionAndNothingElse) {
  const auto& [engine, mechanism] = GetParam();
  auto o = kEngines[std::size_t(engine)];
  o.push_back("replay.mechanism=" + mechanism);
  auto one = o, zero = o, off = o;
  one.push_back("replay.disruption=1");
  off.push_back("replay.enabled=false");
  Traced a, b, c;
  trace(one, a);
  trace(off, b);
  trace(zero, c);
  ASSERT_EQ(count(a.sink, "reward_on"), 2);
  EXPECT_EQ(count(a.sink, "replay_disrupted"), 2);
  EXPECT_EQ(count(a.sink, "replay_injection_start"), 0);
  EXPECT_EQ(count(a.sink, "replay_injection_end"), 0);
  EXPECT_EQ(count(c.sink, "replay_disrupted"), 0);
  EXPECT_EQ(count(c.sink, "replay_injection_start"), 2);
  // A disrupted onset logs its event at the onset itself.
  for (std::size_t k = 0; k + 1 < a.sink.events.size(); ++k)
    if (a.sink.events[k + 1].second == "replay_disrupted") {
      EXPECT_EQ(a.sink.events[k].second, "reward_on");
      EXPECT_EQ(a.sink.events[k].first, a.sink.events[k + 1].first);
    }
  EXPECT_EQ(a.res.W_final, b.res.W_final) << "p = 1 is the non-replay model";
  EXPECT_EQ(a.res.e_final, b.res.e_final);
  EXPECT_EQ(max_rate_diff(a.sink, b.sink), 0.0);
  EXPECT_GT(max_rate_diff(a.sink, c.sink), 5.0) << "the injection drives the place cells at p = 0";
  EXPECT_NE(a.res.W_final, c.res.W_final);
}

INSTANTIATE_TEST_SUITE_P(Disruption, DisruptionEngines,
                         ::testing::Combine(::testing::Values(0, 1, 2), ::testing::ValuesIn(kMechanisms)));

// The drive on both clocks at p = 1, with the paper's rule switch at the first injection: never
// the segment's input, the rule switches where it would with the injection, the period ends on
// time.
TEST(Disruption, OneKeepsTheRuleSwitchAndTheClockOnBothClocks) {
  for (const std::string& mech : kMechanisms)
    for (const char* preset : {"reference", "paper"}) {
      SCOPED_TRACE(std::string(preset) + " " + mech);
      const model::Params p1 = test::preset(preset, {"replay.mechanism=" + mech, "replay.disruption=1"});
      const model::Params p0 = test::preset(preset, {"replay.mechanism=" + mech});
      Protocol a(p1), b(p0), ca(p1), cb(p0);
      sim::ReplayDraws r1(sim::Rng(2, {23})), r2(sim::Rng(2, {23})), r3(sim::Rng(2, {23})), r4(sim::Rng(2, {23}));
      sim::ReplayDraws d1(sim::Rng(2, {24})), d2(sim::Rng(2, {24})), d3(sim::Rng(2, {24})), d4(sim::Rng(2, {24}));
      a.set_replay_draws(&r1), b.set_replay_draws(&r2), ca.set_replay_draws(&r3), cb.set_replay_draws(&r4);
      a.set_disruption_draws(&d1), b.set_disruption_draws(&d2), ca.set_disruption_draws(&d3), cb.set_disruption_draws(&d4);
      for (Protocol* pr : {&a, &b, &ca, &cb}) {
        for (int c = 40; c < 50; ++c) pr->visit(c);
        pr->begin_reward(0.0);
      }
      EXPECT_TRUE(a.disrupted());
      EXPECT_FALSE(b.disrupted());
      EXPECT_EQ(a.plan().size(), b.plan().size()) << "the plan is made either way";
      // Exact clock: sample the drive on a fine grid, stepping both through their switches.
      for (double t = 0.0005; t < p0.reward_duration; t += 0.001) {
        for (Protocol* pr : {&a, &b})
          while (pr->phase() == sim::Phase::goal && sim::reached(t, pr->next_switch(t - 0.001))) pr->switch_at(pr->next_switch(t - 0.001));
        ASSERT_EQ(a.phase(), sim::Phase::goal);
        EXPECT_EQ(a.drive().input, Input::none) << t;
        EXPECT_EQ(a.segment(), -1);
        EXPECT_EQ(a.drive().rule, b.drive().rule) << t;
        EXPECT_EQ(a.drive().lambda, b.drive().lambda);
        EXPECT_EQ(a.drive().reward, b.drive().reward);
      }
      EXPECT_NEAR(a.next_switch(1.9), p0.reward_duration, 1e-12);
      EXPECT_EQ(a.switch_at(p0.reward_duration), Protocol::Switch::period_end);
      // Counted clock.
      bool injected0 = false;
      for (int n = 1;; ++n) {
        const Protocol::Count x = ca.count(0.01 * n), y = cb.count(0.01 * n);
        EXPECT_EQ(x.segment, -1) << n;
        if (!x.ends) {
          EXPECT_EQ(ca.drive().input, Input::none) << n;
        }
        EXPECT_EQ(x.rule, y.rule) << n;
        injected0 = injected0 || y.segment >= 0;
        ASSERT_EQ(x.ends, y.ends) << n;
        if (x.ends) break;
      }
      EXPECT_TRUE(injected0);
      EXPECT_EQ(a.injections() + ca.injections(), 0);
      EXPECT_EQ(a.disruptions(), 1);
      EXPECT_EQ(b.injections(), 1);
    }
}

TEST(Disruption, TheFractionDisruptedIsPWithinABinomialBound) {
  const int n = 20000;
  for (double p : {0.05, 0.3, 0.5, 0.9}) {
    const std::vector<bool> v = disrupted_visits(p, n);
    const double k = double(std::count(v.begin(), v.end(), true));
    const double sd = std::sqrt(n * p * (1 - p));
    EXPECT_LT(std::fabs(k - n * p), 5 * sd) << "p = " << p << ": " << k << " of " << n;
  }
  // In the closed loop: every goal visit is a replay or a disrupted one, about half of them here.
  int visits = 0, disrupted = 0;
  for (int e = 0; e < 12; ++e) {
    Log log;
    const sim::ExperimentResult r = closed_loop({"numerics.integrator=euler", "replay.disruption=0.5"}, e, 30, &log);
    for (const sim::TrialRecord& t : r.trials) {
      SCOPED_TRACE("experiment " + std::to_string(e) + " trial " + std::to_string(t.trial));
      EXPECT_EQ(t.replays + t.replays_disrupted, t.timed_out ? 0 : 1);
      EXPECT_EQ(log.count[t.trial]["replay_disrupted"], t.replays_disrupted);
      EXPECT_EQ(log.count[t.trial]["replay_injection_start"], t.replays);
      visits += !t.timed_out;
      disrupted += t.replays_disrupted;
    }
  }
  ASSERT_GT(visits, 200);
  EXPECT_LT(std::fabs(disrupted - 0.5 * visits), 5 * std::sqrt(0.25 * visits)) << disrupted << " of " << visits;
}

// Common random numbers: the same uniforms at every p, so a visit disrupted at p1 is disrupted at
// every p2 > p1 (in the protocol, and along the visits of closed-loop experiments, whose paths
// differ between the p).
TEST(Disruption, TheVisitsDisruptedAtASmallerPAreASubset) {
  const std::vector<double> ps = {0, 0.1, 0.25, 0.5, 0.75, 0.9, 1};
  std::vector<std::vector<bool>> v;
  for (double p : ps) v.push_back(disrupted_visits(p, 2000));
  for (std::size_t i = 0; i + 1 < ps.size(); ++i)
    for (std::size_t k = 0; k < v[i].size(); ++k)
      if (v[i][k]) {
        ASSERT_TRUE(v[i + 1][k]) << "visit " << k << " at p = " << ps[i] << " and " << ps[i + 1];
      }
  EXPECT_EQ(std::count(v.front().begin(), v.front().end(), true), 0);
  EXPECT_EQ(std::count(v.back().begin(), v.back().end(), true), 2000);
  for (int e = 0; e < 3; ++e) {
    std::vector<std::vector<bool>> visits;
    for (double p : {0.25, 0.5, 0.75}) {
      const sim::ExperimentResult r = closed_loop({"numerics.integrator=euler", "replay.disruption=" + std::to_string(p)}, e, 30);
      visits.emplace_back();
      for (const sim::TrialRecord& t : r.trials)
        if (!t.timed_out) visits.back().push_back(t.replays_disrupted == 1);
    }
    for (std::size_t i = 0; i + 1 < visits.size(); ++i)
      for (std::size_t k = 0; k < std::min(visits[i].size(), visits[i + 1].size()); ++k)
        if (visits[i][k]) {
          EXPECT_TRUE(visits[i + 1][k]) << "experiment " << e << " visit " << k;
        }
  }
}

TEST(Disruption, TrialsOutsideTheRangeAreNeverDisrupted) {
  struct Case {
    std::string text;
    int first, last;  // last = 0: no end
  };
  for (const Case& c : {Case{"5-10", 5, 10}, Case{"12-", 12, 0}, Case{"-3", 1, 3}, Case{"7", 7, 7}, Case{"all", 1, 0}}) {
    SCOPED_TRACE(c.text);
    const std::vector<bool> v = disrupted_visits(1.0, 20, c.text);
    for (int k = 0; k < 20; ++k) {
      const int trial = k + 1;
      EXPECT_EQ(v[std::size_t(k)], trial >= c.first && (c.last == 0 || trial <= c.last)) << "trial " << trial;
    }
    const sim::ExperimentResult r = closed_loop({"numerics.integrator=euler", "replay.disruption=1", "replay.disruption_trials=" + c.text}, 1, 15);
    for (const sim::TrialRecord& t : r.trials) {
      const bool in = t.trial >= c.first && (c.last == 0 || t.trial <= c.last);
      EXPECT_EQ(t.replays_disrupted, in && !t.timed_out ? 1 : 0) << "trial " << t.trial;
      EXPECT_EQ(t.replays, !in && !t.timed_out ? 1 : 0) << "trial " << t.trial;
    }
  }
  // Replay off (or mechanism none): nothing to disrupt, recorded as zero.
  for (const char* off : {"replay.enabled=false", "replay.mechanism=none"}) {
    const sim::ExperimentResult r = closed_loop({"numerics.integrator=euler", "replay.disruption=1", off}, 0, 5);
    for (const sim::TrialRecord& t : r.trials) EXPECT_EQ(t.replays_disrupted + t.replays, 0) << off;
  }
}

TEST(Disruption, TheSameSeedGivesTheSameRunOnOneAndTwoThreads) {
  test::TempDir tmp;
  const std::string args = "run --experiments 4 --trials 6 --body kinematic --integrator euler --quiet --seed 3 --tau-e 0.04 "
                           "--set learn.eta=1 --set replay.disruption=0.5 --set replay.disruption_trials=2- --record-trajectory";
  ASSERT_EQ(test::run_cli(args + " --threads 1 --out " + tmp.str("a")), 0);
  ASSERT_EQ(test::run_cli(args + " --threads 2 --out " + tmp.str("b")), 0);
  const std::string a = test::slurp(tmp.str("a/trials.csv"));
  EXPECT_EQ(a, test::slurp(tmp.str("b/trials.csv")));
  auto events_of = [](int k) {
    char name[64];
    std::snprintf(name, sizeof name, "trajectories/exp_%05d_events.csv", k);
    return std::string(name);
  };
  for (int k = 0; k < 4; ++k) {
    const std::string ev = events_of(k);
    EXPECT_EQ(test::slurp(tmp.str("a/" + ev)), test::slurp(tmp.str("b/" + ev))) << ev;
  }
  // The column is appended to the table, and the events carry the disruption.
  EXPECT_EQ(a.substr(0, a.find('\n')), experiment::trials_header());
  EXPECT_EQ(experiment::trials_header().substr(experiment::trials_header().rfind(',') + 1), "replays_disrupted");
  std::string events;
  for (int k = 0; k < 4; ++k) events += test::slurp(tmp.str("a/" + events_of(k)));
  ASSERT_FALSE(events.empty());
  EXPECT_NE(events.find("replay_disrupted"), std::string::npos);
  // The manifest records the range and a rerun reproduces the run.
  EXPECT_NE(test::slurp(tmp.str("a/manifest.json")).find("\"replay.disruption_trials\": \"2-\""), std::string::npos);
  ASSERT_EQ(test::run_cli("rerun --manifest " + tmp.str("a/manifest.json") + " --out " + tmp.str("c")), 0);
  EXPECT_EQ(a, test::slurp(tmp.str("c/trials.csv")));
}

TEST(Disruption, TheRangeReadsBackFromItsText) {
  const model::ParamSpec& s = *model::find_param("replay.disruption_trials");
  EXPECT_EQ(s.kind, model::Kind::trials);
  for (const auto& [in, out] : std::vector<std::pair<std::string, std::string>>{
           {"all", "all"}, {"5-10", "5-10"}, {" 5 - 10 ", "5-10"}, {"5-", "5-"}, {"-10", "1-10"}, {"1-", "all"}, {"7", "7"}, {"3-3", "3"}}) {
    model::Params p = model::default_params();
    s.set(p, model::parse_value(s, in, "test"));
    EXPECT_EQ(model::format_value(s, p), out) << in;
    model::Params q = model::default_params();
    s.set(q, model::parse_value(s, model::format_value(s, p), "test"));
    EXPECT_EQ(q.disruption_first, p.disruption_first) << in;
    EXPECT_EQ(q.disruption_last, p.disruption_last) << in;
  }
  const model::Params p = test::preset("reference", {"replay.disruption_trials=5-10"});
  EXPECT_EQ(p.disruption_first, 5);
  EXPECT_EQ(p.disruption_last, 10);
  EXPECT_NE(io::to_ini(p).find("disruption_trials = 5-10"), std::string::npos);
}

TEST(Disruption, HostileValuesAreRefusedNamingTheKey) {
  for (const char* v : {"-0.1", "1.5", "nan", "inf", "", "abc"}) {
    const std::string e = error_of({std::string("replay.disruption=") + v});
    EXPECT_NE(e.find("key 'replay.disruption'"), std::string::npos) << v << ": " << e;
  }
  for (const char* v : {"10-5", "0-3", "abc", "", "-", "0", "3-x", "1.5", "5--", "2-3-4", "-0", "1000001", "all-"}) {
    const std::string e = error_of({std::string("replay.disruption_trials=") + v});
    EXPECT_NE(e.find("key 'replay.disruption_trials'"), std::string::npos) << v << ": " << e;
  }
  EXPECT_NE(error_of({"replay.disruption_trials=10-5"}).find("before its first"), std::string::npos);
  EXPECT_NE(error_of({"replay.disruption_trials=0-3"}).find("numbered from 1"), std::string::npos);
  // In a configuration file: the file and the line; on the command line nothing is written.
  test::TempDir tmp;
  test::write_file(tmp.str("bad.ini"), "[replay]\nenabled = true\ndisruption_trials = 10-5\n");
  std::string err;
  EXPECT_EQ(test::run_cli("run --preset " + tmp.str("bad.ini") + " --experiments 1 --trials 1 --quiet --out " + tmp.str("o1"), &err), 2);
  EXPECT_NE(err.find("bad.ini:3"), std::string::npos) << err;
  EXPECT_NE(err.find("replay.disruption_trials"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(tmp.str("o1")));
  EXPECT_EQ(test::run_cli("run --experiments 1 --trials 1 --quiet --set replay.disruption=1.5 --out " + tmp.str("o2"), &err), 2);
  EXPECT_NE(err.find("replay.disruption"), std::string::npos) << err;
  EXPECT_FALSE(std::filesystem::exists(tmp.str("o2")));
}
