// The parameter table, the presets and the config parser's errors.
#include <gtest/gtest.h>

#include <numbers>
#include <set>

#include "common/errors.hpp"
#include "io/config.hpp"
#include "model/params.hpp"
#include "test_support.hpp"

using namespace revreplay;

TEST(Params, EveryKeyIsDeclaredOnceWithUnitRangeAndMeaning) {
  std::set<std::string> keys;
  for (const auto& s : model::param_table()) {
    EXPECT_TRUE(keys.insert(s.key).second) << "duplicate " << s.key;
    EXPECT_FALSE(s.doc.empty()) << s.key;
    EXPECT_NE(s.key.find('.'), std::string::npos) << s.key;
    if (s.kind == model::Kind::real) {
      EXPECT_LE(s.lo, s.def) << s.key;
      EXPECT_LE(s.def, s.hi) << s.key;
    }
  }
}

TEST(Params, TablesOneAndTwoDefaults) {
  const model::Params p = model::default_params();
  EXPECT_EQ(p.alpha, 1.0);
  EXPECT_EQ(p.epsilon, 2.0);
  EXPECT_EQ(p.tau_I, 0.05);
  EXPECT_EQ(p.I_place_max, 50.0);
  EXPECT_EQ(p.field_width, 0.1);
  EXPECT_EQ(p.tau_D, 1.5);
  EXPECT_EQ(p.tau_F, 1.0);
  EXPECT_EQ(p.U, 0.6);
  EXPECT_EQ(p.psi_ss, 0.1);
  EXPECT_EQ(p.psi_max, 4.0);
  EXPECT_EQ(p.tau_psi, 10.0);
  EXPECT_EQ(p.psi_beta, 1.0);
  EXPECT_EQ(p.psi_x_half, 10.0);
  EXPECT_EQ(p.c1, 0.1);
  EXPECT_EQ(p.c2, 20.0);
  EXPECT_EQ(p.sigma, 0.1);
  EXPECT_EQ(p.theta_d_deg, 10.0);
}

TEST(Params, ReferencePresetIsTheDefaults) {
  const model::Params d = model::default_params();
  const model::Params r = test::preset("reference");
  for (const auto& s : model::param_table()) EXPECT_EQ(s.get(d), s.get(r)) << s.key;
}

TEST(Params, PaperPresetSwitchesEveryDifference) {
  const model::Params p = test::preset("paper");
  EXPECT_EQ(p.sigmoid, model::Sigmoid::midpoint);  // row 1: midpoint in both presets
  EXPECT_EQ(p.exploration_y, model::ExplorationY::sample);
  EXPECT_EQ(p.heading_width, model::HeadingWidth::two_theta_d_sq);
  EXPECT_EQ(p.replay_target, model::ReplayTarget::difference);
  EXPECT_EQ(p.weight_norm, model::WeightNorm::l1_initial);
  EXPECT_EQ(p.goal_rule, model::GoalRule::rl_then_supervised);
  EXPECT_NEAR(p.walk_noise, 50.0 * std::numbers::pi / 180.0, 1e-15);
  EXPECT_EQ(p.walk_min_gap, 0.0);
  EXPECT_EQ(p.trial_reset, model::TrialReset::all);
  EXPECT_FALSE(p.inhibition);
  EXPECT_FALSE(p.recurrent_without_replay);
  EXPECT_EQ(p.recurrent_norm, model::RecurrentNorm::unit);
}

TEST(Params, OverridesTurnOneSwitchAtATime) {
  const model::Params p = test::preset("reference", {"learn.replay_target=difference", "learn.tau_e=0.04"});
  EXPECT_EQ(p.replay_target, model::ReplayTarget::difference);
  EXPECT_EQ(p.tau_e, 0.04);
  EXPECT_EQ(p.weight_norm, model::WeightNorm::l2_clip);  // untouched
}

namespace {
std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  return "";
}
}  // namespace

TEST(Params, BadOverridesNameKeyValueAndRange) {
  std::string e = error_of([] { test::preset("reference", {"learn.tau_e=-1"}); });
  EXPECT_NE(e.find("learn.tau_e"), std::string::npos) << e;
  EXPECT_NE(e.find("-1"), std::string::npos) << e;
  EXPECT_NE(e.find("(0, 10000]"), std::string::npos) << e;
  e = error_of([] { test::preset("reference", {"learn.eta=abc"}); });
  EXPECT_NE(e.find("not a finite number"), std::string::npos) << e;
  e = error_of([] { test::preset("reference", {"learn.eta=nan"}); });
  EXPECT_NE(e.find("learn.eta"), std::string::npos) << e;
  e = error_of([] { test::preset("reference", {"no.such=1"}); });
  EXPECT_NE(e.find("unknown key 'no.such'"), std::string::npos) << e;
  e = error_of([] { test::preset("reference", {"action.sigmoid=linear"}); });
  EXPECT_NE(e.find("midpoint|literal"), std::string::npos) << e;
  e = error_of([] { test::preset("reference", {"psi.max=0.05"}); });
  EXPECT_NE(e.find("psi.max"), std::string::npos) << e;
}

TEST(Params, IniErrorsNameFileAndLine) {
  model::Params p = model::default_params();
  std::string e = error_of([&] { io::apply_ini(p, "[learn]\ntau_e = 1\n\n eta = 2x\n", "x.ini"); });
  EXPECT_NE(e.find("x.ini:4"), std::string::npos) << e;
  EXPECT_NE(e.find("learn.eta"), std::string::npos) << e;
  e = error_of([&] { io::apply_ini(p, "[learn]\ntau_e = 1\nbogus = 3\n", "y.ini"); });
  EXPECT_NE(e.find("y.ini:3"), std::string::npos) << e;
  EXPECT_NE(e.find("unknown key 'learn.bogus'"), std::string::npos) << e;
  e = error_of([&] { io::apply_ini(p, "[learn\n", "z.ini"); });
  EXPECT_NE(e.find("z.ini:1"), std::string::npos) << e;
  e = error_of([&] { io::apply_ini(p, "[learn]\ntau_e = 1\ntau_e = 2\n", "d.ini"); });
  EXPECT_NE(e.find("d.ini:3"), std::string::npos) << e;
  e = error_of([&] { io::apply_ini(p, "[learn]\njust text\n", "s.ini"); });
  EXPECT_NE(e.find("s.ini:2"), std::string::npos) << e;
}

TEST(Params, IniRoundTrip) {
  const model::Params p =
      test::preset("paper", {"learn.eta=0.123456789012345", "replay.disruption=0.3", "replay.disruption_trials=5-10"});
  model::Params q = model::default_params();
  io::apply_ini(q, io::to_ini(p), "roundtrip");
  EXPECT_EQ(q.disruption_first, 5);
  EXPECT_EQ(q.disruption_last, 10);
  for (const auto& s : model::param_table()) EXPECT_EQ(s.get(p), s.get(q)) << s.key;
}
