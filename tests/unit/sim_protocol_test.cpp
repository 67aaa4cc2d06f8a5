// The task protocol (sim/protocol.hpp): its phase table, the reward signal's transitions, the
// exact and the counted clock injecting the same segments, and both closed loops logging the
// same protocol (one wall procedure per wall hit, one replay per injection begun).
#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "sim/closed_loop.hpp"
#include "sim/protocol.hpp"
#include "sim/rng.hpp"
#include "test_support.hpp"

using namespace revreplay;
using sim::Input;
using sim::Phase;
using sim::Protocol;

namespace {

model::Rule supervised(const model::Params& p) {
  return p.replay_target == model::ReplayTarget::absolute ? model::Rule::replay_absolute : model::Rule::replay_difference;
}

std::vector<std::string> names(Protocol& pr) {
  std::vector<std::string> out;
  for (const auto& e : pr.events()) out.push_back(e.name);
  pr.events().clear();
  return out;
}

// A path of ten visited cells along row 4.
void walk_row(Protocol& pr) {
  for (int c = 40; c < 50; ++c) pr.visit(c);
}

}  // namespace

class PhaseTable : public ::testing::TestWithParam<std::tuple<std::string, std::string>> {};

TEST_P(PhaseTable, EachPhaseDrivesTheNetworkAsTheTableSays) {
  const auto& [preset, mechanism] = GetParam();
  const model::Params p = test::preset(preset, {"replay.mechanism=" + mechanism});
  const bool replays = mechanism != "none";
  const double lambda_goal = (replays || p.recurrent_without_replay) ? 1.0 : 0.0;
  Protocol pr(p);
  sim::ReplayDraws draws(sim::Rng(1, {23}));
  pr.set_replay_draws(&draws);

  auto expect = [&](Phase ph, double R, double lambda, Input in, model::Rule rule, bool frozen, const char* what) {
    SCOPED_TRACE(what);
    EXPECT_EQ(pr.phase(), ph);
    EXPECT_EQ(pr.drive().reward, R);
    EXPECT_EQ(pr.drive().lambda, lambda);
    EXPECT_EQ(pr.drive().input, in);
    EXPECT_EQ(pr.drive().rule, rule);
    EXPECT_EQ(pr.drive().frozen, frozen);
  };
  expect(Phase::explore, 0, 0, Input::pose, model::Rule::explore, false, "start");
  EXPECT_EQ(pr.next_switch(0.0), INFINITY);

  walk_row(pr);
  const double t_on = 5.0;
  pr.begin_reward(t_on);
  const model::Rule before = p.goal_rule == model::GoalRule::target_throughout ? supervised(p) : model::Rule::explore;
  expect(Phase::goal, 1, lambda_goal, Input::none, before, false, "onset");
  ASSERT_EQ(pr.plan().empty(), !replays);
  // The exact clock: every segment edge, then the end of the period.
  const model::replay::Plan& plan = pr.plan();
  for (int k = 0; k < plan.size(); ++k) {
    EXPECT_NEAR(pr.next_switch(t_on), t_on + plan[k].start, 1e-12) << "segment " << k;
    const double t = pr.next_switch(t_on);
    EXPECT_EQ(pr.switch_at(t), Protocol::Switch::segment);
    expect(Phase::goal, 1, lambda_goal, Input::segment, supervised(p), false, "injecting");
    EXPECT_EQ(pr.segment(), k);
    const double off = pr.next_switch(t);
    EXPECT_NEAR(off, t_on + plan[k].start + plan[k].length, 1e-12);
    if (k + 1 == plan.size() || plan[k + 1].start > plan[k].start + plan[k].length + 1e-12) {
      EXPECT_EQ(pr.switch_at(off), Protocol::Switch::segment);
      EXPECT_EQ(pr.segment(), -1);
      EXPECT_EQ(pr.drive().input, Input::none);
    } else {
      // Back to back: the next segment begins at the same switch.
      EXPECT_EQ(pr.switch_at(off), Protocol::Switch::segment);
      EXPECT_EQ(pr.segment(), k + 1);
      EXPECT_NEAR(pr.next_switch(off), t_on + plan[k + 1].start + plan[k + 1].length, 1e-12);
      ++k;
      for (; k + 1 < plan.size(); ++k) EXPECT_EQ(pr.switch_at(pr.next_switch(off)), Protocol::Switch::segment);
      EXPECT_EQ(pr.switch_at(pr.next_switch(off)), Protocol::Switch::segment);
      EXPECT_EQ(pr.segment(), -1);
    }
  }
  EXPECT_NEAR(pr.next_switch(t_on), t_on + p.reward_duration, 1e-12);
  EXPECT_EQ(pr.switch_at(t_on + p.reward_duration), Protocol::Switch::period_end);
  expect(Phase::explore, 0, 0, Input::pose, model::Rule::explore, false, "after the period");
  pr.reset(t_on + p.reward_duration, "reset");
  EXPECT_EQ(pr.path().size(), 0) << "a reset starts the path afresh";
  std::vector<std::string> want = {"reward_on"};
  if (replays) want.insert(want.end(), {"replay_injection_start", "replay_injection_end"});
  want.push_back("reset");
  EXPECT_EQ(names(pr), want);
  EXPECT_EQ(pr.injections(), replays ? 1 : 0);
  EXPECT_EQ(pr.periods(), 1);

  // The published wall (wall.network = frozen): hold until the manoeuvre ends.
  const model::Params h = test::preset(preset, {"replay.mechanism=" + mechanism, "wall.network=frozen"});
  Protocol held(h);
  Protocol& pw = p.wall_network == model::WallNetwork::frozen ? pr : held;
  pw.begin_wall(10.0);
  EXPECT_EQ(pw.phase(), Phase::hold);
  EXPECT_EQ(pw.drive().reward, 0.0);
  EXPECT_EQ(pw.drive().input, Input::none);
  EXPECT_TRUE(pw.drive().frozen);
  EXPECT_EQ(pw.next_switch(10.0), INFINITY) << "hold ends by end_hold, not by a clock";
  pw.reset(10.0, "wall_reset");
  EXPECT_EQ(pw.phase(), Phase::hold);
  pw.end_hold(12.5);
  EXPECT_EQ(pw.phase(), Phase::explore);
  EXPECT_EQ(pw.drive().input, Input::pose);
  EXPECT_FALSE(pw.drive().frozen);
  EXPECT_EQ(names(pw), (std::vector<std::string>{"wall", "wall_reset", "wall_end"}));

  // wall.network = running: R = -1 on the pose's input, for wall.duration.
  const model::Params q = test::preset(preset, {"replay.mechanism=" + mechanism, "wall.network=running"});
  Protocol run(q);
  run.begin_wall(3.0);
  EXPECT_EQ(run.phase(), Phase::wall_running);
  EXPECT_EQ(run.drive().reward, -1.0);
  EXPECT_EQ(run.drive().lambda, 0.0);
  EXPECT_EQ(run.drive().input, Input::pose);
  EXPECT_EQ(run.drive().rule, model::Rule::explore);
  EXPECT_NEAR(run.next_switch(3.0), 3.0 + q.wall_reward_duration, 1e-12);
  EXPECT_EQ(run.switch_at(3.0 + q.wall_reward_duration), Protocol::Switch::wall_end);
  EXPECT_EQ(run.phase(), Phase::explore);
  EXPECT_EQ(names(run), (std::vector<std::string>{"wall", "wall_end"}));
}

INSTANTIATE_TEST_SUITE_P(Presets, PhaseTable,
                         ::testing::Combine(::testing::Values("reference", "paper"),
                                            ::testing::Values("reverse", "forward", "shuffled", "none")));

TEST(Protocol, TheRewardSignalAsksForTheSameTransitionsInEveryPhase) {
  const model::Params p = test::preset("reference", {"wall.network=running"});
  const model::Params frozen = test::preset("reference", {"wall.network=frozen"});
  // Phase reached by a sequence of transitions, then what R = -1, 0, +1 asks for there.
  struct Case {
    Phase phase;
    std::string want[3];  // R = -1, 0, +1: "" or "end_hold", "begin_wall", "begin_reward", joined by "+"
  };
  auto asked = [](const sim::SignalActions& a) {
    std::string s;
    auto add = [&](bool on, const std::string& n) {
      if (!on) return;
      if (!s.empty()) s.push_back('+');
      s.append(n);
    };
    add(a.end_hold, "end_hold");
    add(a.begin_wall, "begin_wall");
    add(a.begin_reward, "begin_reward");
    return s;
  };
  const std::vector<Case> cases = {
      {Phase::explore, {"begin_wall", "", "begin_reward"}},
      {Phase::goal, {"begin_wall", "", ""}},
      {Phase::wall_running, {"", "", "begin_reward"}},
      {Phase::hold, {"", "end_hold", "end_hold+begin_reward"}},
  };
  for (const Case& c : cases) {
    const model::Params& q = c.phase == Phase::hold ? frozen : p;
    Protocol pr(q);
    if (c.phase == Phase::goal) pr.begin_reward(1.0);
    if (c.phase == Phase::wall_running || c.phase == Phase::hold) pr.begin_wall(1.0);
    ASSERT_EQ(pr.phase(), c.phase);
    for (int r = -1; r <= 1; ++r) EXPECT_EQ(asked(pr.on_signal(r)), c.want[r + 1]) << sim::phase_name(c.phase) << " R = " << r;
  }
}

// The counted clock (published) and the exact clock (continuous) inject the same segments: the
// k-th iteration of the published window injects the segment the exact clock has on at the
// slot's midpoint t_on + start_0 + (k + 1/2) dt, and the period lasts 200 iterations = 2 s.
TEST(Protocol, TheCountedClockInjectsTheExactClocksSegmentAtEachSlotMidpoint) {
  for (const char* mechanism : {"reverse", "forward", "shuffled"}) {
    for (const char* cd : {"0.01", "0.02", "0.015"}) {
      SCOPED_TRACE(std::string(mechanism) + " cell_duration " + cd);
      const model::Params p = test::preset("reference", {std::string("replay.mechanism=") + mechanism,
                                                         std::string("replay.cell_duration=") + cd});
      sim::ReplayDraws d1(sim::Rng(4, {23})), d2(sim::Rng(4, {23}));
      Protocol counted(p), exact(p);
      counted.set_replay_draws(&d1);
      exact.set_replay_draws(&d2);
      walk_row(counted);
      walk_row(exact);
      counted.begin_reward(0.0);
      exact.begin_reward(0.0);
      const model::replay::Plan& plan = exact.plan();
      ASSERT_EQ(counted.plan().size(), plan.size());
      for (int k = 0; k < plan.size(); ++k) ASSERT_EQ(counted.plan()[k].cell, plan[k].cell) << "same draws, same plan";
      // The exact clock's segment at time t (-1: none).
      std::vector<std::pair<double, int>> edges;  // (time, segment from then on)
      while (exact.phase() == Phase::goal) {
        const double t = exact.next_switch(edges.empty() ? 0.0 : edges.back().first);
        exact.switch_at(t);
        edges.emplace_back(t, exact.phase() == Phase::goal ? exact.segment() : -1);
      }
      auto exact_at = [&](double t) {
        int s = -1;
        for (const auto& [te, seg] : edges)
          if (te <= t) s = seg;
        return s;
      };
      int iterations = 0, window_k = 0, first = -1;
      std::map<int, int> per_segment;
      while (counted.phase() == Phase::goal) {
        const Protocol::Count c = counted.count(0.01 * (iterations + 1));
        ++iterations;
        if (c.window) {
          const double mid = plan[0].start + (window_k + 0.5) * p.dt;
          EXPECT_EQ(c.segment, exact_at(mid)) << "iteration " << iterations;
          ++window_k;
        } else {
          EXPECT_EQ(c.segment, -1);
        }
        if (c.window && first < 0) first = iterations;
        if (c.segment >= 0) ++per_segment[c.segment];
        EXPECT_EQ(c.rule, supervised(p)) << "reference: target_throughout";
        EXPECT_EQ(c.ends, counted.phase() == Phase::explore);
      }
      EXPECT_EQ(iterations, 200);
      EXPECT_EQ(first, 100) << "the published window opens on the first iteration with t_r > 1";
      EXPECT_NEAR(window_k * p.dt, plan[plan.size() - 1].start + plan[plan.size() - 1].length - plan[0].start, 1.01 * p.dt);
      EXPECT_EQ(int(per_segment.size()), plan.size()) << "every segment gets its iterations";
      EXPECT_EQ(counted.injections(), 1);
      EXPECT_EQ(counted.periods(), 1);
    }
  }
}

namespace {

struct Log final : sim::ExperimentObserver {
  std::map<int, std::map<std::string, int>> count;  // trial -> event -> count
  std::vector<std::string> order;
  void event(const sim::ExperimentSpec&, int trial, double, const std::string& n) override {
    ++count[trial][n];
    order.push_back(n);
  }
};

}  // namespace

class BothLoops : public ::testing::TestWithParam<std::vector<std::string>> {};

// Whatever the engine, the log of a closed loop is the protocol's: per trial one wall, wall_reset
// and wall_end per wall hit, one reward_on and one reset per goal visit, as many
// replay_injection_start as the trial record's replays, and a timeout for every timed-out trial
// that did not give up at the wall.
TEST_P(BothLoops, LogOneWallProcedurePerWallHitAndOneReplayPerInjection) {
  std::vector<std::string> o = GetParam();
  o.insert(o.end(), {"learn.tau_e=0.04", "learn.eta=1", "trial.timeout=30"});
  const model::Params p = test::preset("reference", o);
  sim::ExperimentSpec spec;
  spec.seed = 3;
  spec.trials = 6;
  int walls = 0, goals = 0;
  for (int k = 0; k < 2; ++k) {
    spec.index = k;
    Log log;
    const sim::ExperimentResult r = sim::run_experiment(p, spec, &log);
    for (const sim::TrialRecord& t : r.trials) {
      std::map<std::string, int>& c = log.count[t.trial];
      SCOPED_TRACE("experiment " + std::to_string(k) + " trial " + std::to_string(t.trial));
      EXPECT_EQ(c["wall"], t.wall_hits);
      EXPECT_EQ(c["wall_reset"], t.wall_hits);
      EXPECT_EQ(c["wall_end"], t.wall_hits);
      EXPECT_EQ(c["replay_injection_start"], t.replays);
      EXPECT_EQ(c["replay_injection_end"], t.replays);
      EXPECT_EQ(c["reward_on"], t.timed_out ? 0 : 1);
      EXPECT_EQ(c["reset"], t.timed_out ? 0 : 1);
      EXPECT_EQ(c["goal"], t.timed_out ? 0 : 1);
      EXPECT_EQ(c["timeout"] + c["stuck_at_wall"], t.timed_out ? 1 : 0);
      EXPECT_EQ(t.replays, t.timed_out ? 0 : 1) << "replay on: one injection per goal visit";
      walls += t.wall_hits;
      goals += t.timed_out ? 0 : 1;
    }
  }
  EXPECT_GT(walls, 0) << "the test needs wall hits";
  EXPECT_GT(goals, 0) << "the test needs goal visits";
}

INSTANTIATE_TEST_SUITE_P(Engines, BothLoops,
                         ::testing::Values(std::vector<std::string>{"numerics.integrator=euler"},
                                           std::vector<std::string>{"numerics.integrator=euler", "body.model=ode"},
                                           std::vector<std::string>{"numerics.integrator=cvode", "body.model=kinematic"},
                                           std::vector<std::string>{"numerics.integrator=euler", "numerics.euler_scheme=plain",
                                                                    "body.model=kinematic"}));
