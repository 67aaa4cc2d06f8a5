// Test-only examples of the four extension points that are one file plus one registration line:
// a body (body/registry.hpp), an integrator (integrate/registry.hpp), a task
// (model/task/kind.hpp) and a replay mechanism (model/replay/mechanism.hpp). Each toy below is
// what its file in src/ would hold; its registry is built the way src/<room>/registry.cpp builds
// the real one, from a list in which the toy's X(name) line is the only addition. The checks
// use each toy only through the interface the simulator uses.
#include <gtest/gtest.h>

#include <cmath>
#include <memory>
#include <numbers>

#include "body/registry.hpp"
#include "common/registry.hpp"
#include "integrate/registry.hpp"
#include "model/replay/mechanism.hpp"
#include "model/task/kind.hpp"
#include "test_support.hpp"

using namespace revreplay;

// ---- a body: src/body/toy_body.cpp would hold this -------------------------------------------
namespace ex_body {

class Teleporter final : public body::Body {
 public:
  explicit Teleporter(const body::BodyConfig& c) : cfg_(c) {}
  void reset(const body::Pose& p) override { pose_ = p; }
  void command(double v, double omega) override { v_ = v, w_ = omega; }
  void step(double dt) override {
    pose_.x += v_ * std::cos(pose_.theta) * dt;
    pose_.y += v_ * std::sin(pose_.theta) * dt;
    pose_.theta = std::fmod(pose_.theta + w_ * dt + 2 * std::numbers::pi, 2 * std::numbers::pi);
    t_ += dt;
  }
  double time() const override { return t_; }
  body::Pose pose() const override { return pose_; }
  body::Twist twist() const override { return {v_ * std::cos(pose_.theta), v_ * std::sin(pose_.theta), w_}; }
  double sonar() const override { return cfg_.sonar_max; }
  bool wall_contact() const override { return false; }
  std::vector<double> save() const override { return {pose_.x, pose_.y, pose_.theta, t_}; }
  void restore(const std::vector<double>& s) override { pose_ = {s[0], s[1], s[2]}, t_ = s[3]; }
  std::string name() const override { return "toy"; }

 private:
  body::BodyConfig cfg_;
  body::Pose pose_;
  double v_ = 0, w_ = 0, t_ = 0;
};

class Toy final : public body::Kind {
 public:
  std::string summary() const override { return "a toy that goes where it is told"; }
  std::unique_ptr<body::Body> make(const body::BodyConfig& c) const override { return std::make_unique<Teleporter>(c); }
  // Faster than a differential drive: it says so, and the event finder scans accordingly.
  body::SpeedBounds bounds(const body::BodyConfig& c) const override { return {2 * c.max_wheel_speed, 10.0}; }
};

const body::Kind& toy_body() {
  static const Toy k;
  return k;
}

}  // namespace ex_body

// ---- an integrator: src/integrate/toy_integrator.cpp -----------------------------------------
namespace ex_integrator {

// Explicit midpoint on a fixed grid.
class Midpoint final : public integrate::Integrator {
 public:
  Midpoint(integrate::System& s, const integrate::Options& o) : sys_(s), dt_(o.dt), y_(std::size_t(s.size())), k_(y_), m_(y_) {}
  void reset(double t0, const double* y0) override {
    t_ = t0;
    std::copy(y0, y0 + y_.size(), y_.begin());
  }
  integrate::Advance advance(double tout, double) override {
    while (t_ < tout - 1e-12) {
      const double h = std::min(dt_, tout - t_);
      sys_.rhs(t_, y_.data(), k_.data());
      for (std::size_t i = 0; i < y_.size(); ++i) m_[i] = y_[i] + 0.5 * h * k_[i];
      sys_.rhs(t_ + 0.5 * h, m_.data(), k_.data());
      for (std::size_t i = 0; i < y_.size(); ++i) y_[i] += h * k_[i];
      sys_.project(y_.data());
      t_ += h;
    }
    return integrate::Advance::reached;
  }
  double t() const override { return t_; }
  const double* y() const override { return y_.data(); }
  const std::vector<int>& roots_found() const override { return none_; }
  integrate::Stats stats() const override { return {}; }
  std::string name() const override { return "midpoint"; }

 private:
  integrate::System& sys_;
  double dt_, t_ = 0;
  std::vector<double> y_, k_, m_;
  std::vector<int> none_;
};

class Toy final : public integrate::Kind {
 public:
  std::string summary() const override { return "explicit midpoint (a toy)"; }
  std::unique_ptr<integrate::Integrator> make(integrate::System& s, const integrate::Options& o) const override {
    return std::make_unique<Midpoint>(s, o);
  }
};

const integrate::Kind& toy_integrator() {
  static const Toy k;
  return k;
}

}  // namespace ex_integrator

// ---- a task: src/model/task/toy.cpp ----------------------------------------------------------
namespace ex_task {

class Alternating final : public model::task::Kind {
 public:
  std::string summary() const override { return "the goal alternates between (goal.x, goal.y) and its mirror image"; }
  model::task::GoalRegion goal(const model::Params& p, int trial) const override {
    return {trial % 2 ? p.goal_x : -p.goal_x, trial % 2 ? p.goal_y : -p.goal_y, p.goal_half_width};
  }
};

const model::task::Kind& toy_task() {
  static const Alternating k;
  return k;
}

}  // namespace ex_task

// ---- a replay mechanism: src/model/replay/toy.cpp --------------------------------------------
namespace ex_mechanism {

class FirstCell final : public model::replay::Mechanism {
 public:
  std::string summary() const override { return "the field centre of the first visited cell, once (a toy)"; }
  void plan(const model::Params& p, const model::replay::Path& path, model::replay::Draws*, model::replay::Plan& out) const override {
    std::array<int, model::replay::Path::kCapacity> cells{};
    if (model::replay::last_visits(p, path, cells) > 0) out.add(p.replay_delay, p.replay_cell_duration, cells[0]);
  }
};

const model::replay::Mechanism& toy_mechanism() {
  static const FirstCell k;
  return k;
}

}  // namespace ex_mechanism

// ---- the registration lines: each list is the room's, plus one line -------------------------
namespace ex_body {
const body::Kind& ode_body() { return body::registry().at(body::registry().index_of("ode")); }
using Registered = body::Kind;
#define REVREPLAY_ENTRY_FN(name) name##_body
#define TOY_BODIES(X) \
  X(ode)              \
  X(toy)
REVREPLAY_DEFINE_REGISTRY("body.model", TOY_BODIES)
#undef REVREPLAY_ENTRY_FN
}  // namespace ex_body

namespace ex_integrator {
const integrate::Kind& euler_integrator() { return integrate::registry().at(integrate::registry().index_of("euler")); }
using Registered = integrate::Kind;
#define REVREPLAY_ENTRY_FN(name) name##_integrator
#define TOY_INTEGRATORS(X) \
  X(euler)                 \
  X(toy)
REVREPLAY_DEFINE_REGISTRY("numerics.integrator", TOY_INTEGRATORS)
#undef REVREPLAY_ENTRY_FN
}  // namespace ex_integrator

namespace ex_task {
using Registered = model::task::Kind;
#define REVREPLAY_ENTRY_FN(name) name##_task
#define TOY_TASKS(X) X(toy)
REVREPLAY_DEFINE_REGISTRY("task.kind", TOY_TASKS)
#undef REVREPLAY_ENTRY_FN
}  // namespace ex_task

namespace ex_mechanism {
using Registered = model::replay::Mechanism;
#define REVREPLAY_ENTRY_FN(name) name##_mechanism
#define TOY_MECHANISMS(X) X(toy)
REVREPLAY_DEFINE_REGISTRY("replay.mechanism", TOY_MECHANISMS)
#undef REVREPLAY_ENTRY_FN
}  // namespace ex_mechanism

TEST(RegistrationExamples, ABodyIsOneFileAndOneLine) {
  const Registry<body::Kind>& r = ex_body::registry();
  EXPECT_EQ(r.names(), (std::vector<std::string>{"ode", "toy"}));
  EXPECT_NE(r.documentation("robot body:", ", ").find("toy, a toy that goes where it is told"), std::string::npos);
  const body::BodyConfig cfg;
  const body::Kind& k = r.at(r.index_of("toy"));
  EXPECT_EQ(k.bounds(cfg).linear, 2 * cfg.max_wheel_speed);
  auto b = k.make(cfg);
  b->reset({0, 0, 0});
  b->command(0.2, 0);
  b->step(1.0);
  EXPECT_NEAR(b->pose().x, 0.2, 1e-15);
}

TEST(RegistrationExamples, AnIntegratorIsOneFileAndOneLine) {
  const Registry<integrate::Kind>& r = ex_integrator::registry();
  EXPECT_EQ(r.names(), (std::vector<std::string>{"euler", "toy"}));
  struct Decay final : integrate::System {
    int size() const override { return 1; }
    void rhs(double, const double* y, double* d) override { d[0] = -y[0]; }
  } sys;
  integrate::Options opt;
  opt.dt = 0.01;
  const integrate::Kind& k = r.at(r.index_of("toy"));
  EXPECT_EQ(k.scope(), integrate::Scope::full_state);  // the full-state engine drives it
  auto integ = k.make(sys, opt);
  const double y0 = 1.0;
  integ->reset(0.0, &y0);
  integ->advance(1.0, 1.0);
  EXPECT_NEAR(integ->y()[0], std::exp(-1.0), 1e-5);  // second order
}

TEST(RegistrationExamples, ATaskIsOneFileAndOneLine) {
  const Registry<model::task::Kind>& r = ex_task::registry();
  const model::Params p = test::preset("reference");
  const model::task::Kind& k = r.at(r.index_of("toy"));
  EXPECT_EQ(k.goal(p, 1).y, p.goal_y);
  EXPECT_EQ(k.goal(p, 2).y, -p.goal_y);
  EXPECT_NE(r.documentation("the task:", ", ").find("toy, the goal alternates"), std::string::npos);
}

TEST(RegistrationExamples, AReplayMechanismIsOneFileAndOneLine) {
  const Registry<model::replay::Mechanism>& r = ex_mechanism::registry();
  const model::Params p = test::preset("reference");
  model::replay::Path path;
  for (int c : {42, 43, 44}) path.visit(c);
  model::replay::Plan plan;
  r.at(r.index_of("toy")).plan(p, path, nullptr, plan);
  ASSERT_EQ(plan.size(), 1);
  EXPECT_EQ(plan[0].start, p.replay_delay);
}
