#include "sim/closed_loop.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>

#include "body/registry.hpp"
#include "common/errors.hpp"
#include "common/stop.hpp"
#include "sim/continuous_engine.hpp"
#include "sim/decision.hpp"
#include "sim/episode.hpp"
#include "sim/event_finder.hpp"
#include "sim/pose_source.hpp"
#include "sim/published_engine.hpp"
#include "sim/rng.hpp"
#include "sim/task.hpp"
#include "sim/trace.hpp"

namespace revreplay::sim {


namespace {

constexpr double kPoseDt = 0.01;        // s between recorded poses (ExperimentObserver::pose)
constexpr double kKnotTol = 1e-12;      // s, a knot or a target this close is reached
constexpr double kExploredTol = 1e-9;   // s of exploration below which none happened

// The registered body of body.model (or the spec's outside robot), polling `stop` between its
// physics substeps.
std::unique_ptr<body::Body> make_body(const model::Params& p, const ExperimentSpec& spec, const std::atomic<bool>* stop) {
  body::BodyConfig cfg = body_config(p);
  cfg.stop = stop;
  if (spec.robot) return spec.robot->make_body(cfg);
  return body::registry().at(p.body_model).make(cfg);
}

std::vector<double> initial_weights(const model::Network& net, const ExperimentSpec& spec) {
  if (spec.initial_weights) {
    if (spec.initial_weights->size() != std::size_t(net.n_syn()))
      throw InputError("initial weights: " + std::to_string(spec.initial_weights->size()) + " values, expected " +
                       std::to_string(net.n_syn()) + " (action.count x place.grid_n^2 = " + std::to_string(net.n_action()) +
                       " x " + std::to_string(net.n_place()) + ")");
    return *spec.initial_weights;
  }
  Rng rng(spec.seed, {spec.shared_condition, std::uint64_t(spec.index), streams::kWeights});
  return random_weights(net, rng);
}

// The shuffled replay's stream: per condition, like the decisions' noise.
Rng replay_stream(const ExperimentSpec& spec) { return Rng(spec.seed, {spec.condition, std::uint64_t(spec.index), streams::kReplay}); }
// The disruption's stream: shared by paired conditions, like the weights and the starts, so the
// visits disrupted at p1 < p2 are a subset of those at p2 (common random numbers).
Rng disruption_stream(const ExperimentSpec& spec) {
  return Rng(spec.seed, {spec.shared_condition, std::uint64_t(spec.index), streams::kDisruption});
}

// ------------------------------------------------------------------------------------------
// What both clocks share: the experiment's network, streams, body, task and trial rules.
struct Context {
  Context(const model::Params& p_, const ExperimentSpec& spec_, ExperimentObserver* obs_, const std::atomic<bool>* stop_)
      : p(p_), spec(spec_), obs(obs_), stop(stop_), net(p_), W0(initial_weights(net, spec_)), replay_draws(replay_stream(spec_)),
        disruption_draws(disruption_stream(spec_)),
        starts(spec_.seed, {spec_.shared_condition, std::uint64_t(spec_.index), streams::kStarts}),
        drng(spec_.seed, {spec_.condition, std::uint64_t(spec_.index), streams::kDecisions}), dm(net, drng),
        body(make_body(p_, spec_, stop_)), task(p_), man(p_), ep(p_, spec_, obs_, task) {}
  bool stopped() const { return stop_requested(stop); }

  const model::Params& p;
  const ExperimentSpec& spec;
  ExperimentObserver* obs;
  const std::atomic<bool>* stop;
  const model::Network net;
  const std::vector<double> W0;
  ReplayDraws replay_draws;
  ReplayDraws disruption_draws;
  Rng starts, drng;
  DecisionMaker dm;
  std::unique_ptr<body::Body> body;
  Task task;  // (an outside agent may set the goal: ExperimentObserver::setup_trial)
  const Manoeuvre man;
  Episode ep;
};

// What the Episode tests (Episode::first), as a clock sees them.
struct Probe {
  bool goal = false, timed_out = false, wall = false;
  bool interrupted = false;  // the stop flag, seen inside the probe
};

// A clock of the closed loop: how exploration, the reward period and the wall manoeuvre advance
// the engine and the body. The driver (drive(), below) runs the trials on it.
class Clock {
 public:
  virtual ~Clock() = default;
  virtual Engine& engine() = 0;
  virtual double now() const = 0;  // the experiment clock (robot seconds)
  virtual void begin_trial(int trial) = 0;  // after the body's reset and Episode::begin
  virtual Probe probe() = 0;
  virtual void explore() = 0;         // none of the tests holds: exploration goes on
  virtual bool reward_period() = 0;   // false: interrupted
  virtual bool manoeuvre() = 0;       // false: interrupted
  virtual const TrialRecord& end_trial() = 0;
};

// ------------------------------------------------------------------------------------------
// The counted clock: the published 10 ms loop on the published engine (sim/published_engine.hpp).
// One iteration (docs/model.md §N8.1): the tests, then the network step on the current pose, a
// decision when due, the move.
class CountedClock final : public Clock {
 public:
  explicit CountedClock(Context& c)
      : p_(c.p), spec_(c.spec), obs_(c.obs), stop_(c.stop), net_(c.net), eng_(net_, c.W0.data()), dm_(c.dm), body_(c.body),
        man_(c.man), task_(c.task), ep_(c.ep), dt_(p_.dt), rdt_(p_.robot_time_per_iteration),
        decision_dt_(p_.decision_clock == model::DecisionClock::robot ? rdt_ : dt_),
        per_decision_(std::max(1L, std::lround(p_.decision_interval / decision_dt_))),
        timeout_iters_(std::lround(task_.timeout() / dt_)),
        sample_mode_(p_.exploration_y == model::ExplorationY::sample), poses_(obs_ && obs_->wants_poses()),
        act_dt_(obs_ ? obs_->activity_interval() : 0.0) {
    eng_.set_replay_draws(&c.replay_draws);
    eng_.set_disruption_draws(&c.disruption_draws);
  }

  Engine& engine() override { return eng_; }
  double now() const override { return robot_clock_; }
  void begin_trial(int) override { t_ = Trial{}; }
  // The tests at the current pose, before the iteration.
  Probe probe() override {
    q_ = body_->pose();
    eng_.set_time(robot_clock_);
    const std::optional<bool> signal = spec_.robot ? spec_.robot->at_goal() : std::nullopt;
    const bool goal = signal ? *signal : task_.in_goal(ep_.trial(), q_.x, q_.y);
    return {goal, t_.it >= timeout_iters_, body_->sonar() < p_.sonar_threshold, false};
  }
  void explore() override { explore_step(t_, q_); }
  bool reward_period() override { return reward_period(q_); }
  bool manoeuvre() override { return wall_manoeuvre(); }
  const TrialRecord& end_trial() override {
    eng_.check_finite(ep_.trial());
    eng_.trial_reset();
    return ep_.finish(double(t_.it) * dt_, t_.robot);
  }

 private:
  // The trial's clocks.
  struct Trial {
    long it = 0;       // exploration iterations (the trial's network clock)
    double robot = 0;  // robot seconds of exploration
  };

  bool stopped() const { return stop_requested(stop_); }
  void forward_events() { ep_.forward(eng_.events()); }

  // R = +1 until the stepper ends the period (reset); the robot stands (or drives on, with
  // protocol.reward_motion = driving: the stepper reads no pose in this period).
  bool reward_period(const body::Pose& q) {
    const int trial = ep_.trial();
    const bool drive = p_.reward_motion == model::RewardMotion::driving;
    if (!drive) body_->command(0, 0);
    ep_.goal(robot_clock_, eng_);
    body::Pose r = q;
    eng_.begin_reward();
    do {
      eng_.set_time(robot_clock_);
      eng_.reward_iteration();
      forward_events();
      robot_clock_ += rdt_;
      if (drive) {
        body_->command(p_.speed, heading_command(p_, ep_.target(), r.theta));
        body_->step(rdt_);
        r = body_->pose();
      }
      if (poses_) obs_->pose(spec_, trial, robot_clock_, r, 1);
      sample(trial, r, 1);
    } while (eng_.phase() == Phase::goal && !stopped());
    ep_.reward_done(eng_);
    return !stopped();
  }

  // The 50 frozen R = -1 updates, then e and psi reset; the robot backs up and turns with the
  // network frozen; afterwards the target is the new heading (docs/model.md §N8.4).
  bool wall_manoeuvre() {
    const int trial = ep_.trial();
    eng_.begin_wall();
    forward_events();
    double s = 0;
    while (s < man_.turn_until - 1e-12) {
      double v, w, next;
      man_.command(s, v, w, next);
      body_->command(v, w);
      const double h = std::max(std::min(rdt_, next - s), 1e-9);
      const body::Pose before = body_->pose();
      body_->step(h);
      s += h;
      robot_clock_ += h;
      moved(before, h, v);
      if (poses_) obs_->pose(spec_, trial, robot_clock_, body_->pose(), -1);
      sample(trial, body_->pose(), -1);
    }
    if (stopped()) return false;
    eng_.set_time(robot_clock_);
    eng_.end_hold();
    forward_events();
    ep_.after_wall(body_->pose().theta);
    return true;
  }

  // The network step on the current pose, a decision when due (on the y~ just computed), the move.
  void explore_step(Trial& t, const body::Pose& q) {
    eng_.explore(q.x, q.y, q.theta);
    ++t.it;
    ep_.explored();
    if (t.it % per_decision_ == 0) {
      const Decision d = dm_.decide(eng_.stepper().ytilde(), q.theta, double(t.it) * decision_dt_);
      ep_.decide(d);
      if (ep_.steered())
        ep_.steer({robot_clock_, double(t.it) * dt_, q, eng_.stepper().x(), d.target, d.magnitude, d.random_walk});
      if (sample_mode_) eng_.set_held_y(dm_.y());
    }
    body_->command(p_.speed, heading_command(p_, ep_.target(), q.theta));
    body_->step(rdt_);
    robot_clock_ += rdt_;
    t.robot += rdt_;
    moved(q, rdt_, p_.speed);
    if (poses_) obs_->pose(spec_, ep_.trial(), robot_clock_, body_->pose(), 0);
    sample(ep_.trial(), body_->pose(), 0);
  }

  void moved(const body::Pose& a, double h, double v) {
    const body::Pose b = body_->pose();
    ep_.moved(robot_clock_, h, v, std::hypot(b.x - a.x, b.y - a.y));
  }

  // Activity: the state after the iteration (or manoeuvre step) whose robot clock reaches the
  // next sample time k * interval; at most one sample per iteration.
  void sample(int trial, const body::Pose& q, int reward) {
    const double now = robot_clock_;
    if (!(act_dt_ > 0) || now < double(act_k_) * act_dt_ - 1e-9) return;
    ActivitySample a;
    a.t = now;
    a.pose = q;
    a.reward = reward;
    a.rates = eng_.stepper().x();
    net_.population_vector(eng_.stepper().ytilde(), a.action_angle, a.action_magnitude);
    obs_->activity(spec_, trial, a);
    act_k_ = std::max(act_k_ + 1, long(std::floor(now / act_dt_ + 1e-9)) + 1);
  }

  const model::Params& p_;
  const ExperimentSpec& spec_;
  ExperimentObserver* obs_;
  const std::atomic<bool>* stop_;
  const model::Network& net_;
  PublishedEngine eng_;
  DecisionMaker& dm_;
  std::unique_ptr<body::Body>& body_;
  const Manoeuvre& man_;
  const Task& task_;
  Episode& ep_;
  const double dt_, rdt_, decision_dt_;  // decisions on network-iteration or robot time (protocol.decision_clock)
  const long per_decision_, timeout_iters_;
  const bool sample_mode_, poses_;
  const double act_dt_;
  long act_k_ = 1;
  double robot_clock_ = 0;
  Trial t_;
  body::Pose q_;  // the pose of the current iteration
};

// ------------------------------------------------------------------------------------------
// The exact clock (the continuous engines): the body runs ahead to the next decision, events are
// located on its path (sim/event_finder.hpp), the network is integrated exactly up to them.
class ExactClock final : public Clock {
 public:
  explicit ExactClock(Context& c)
      : p_(c.p), spec_(c.spec), obs_(c.obs), stop_(c.stop), net_(c.net),
        eng_owner_(make_continuous_engine(net_, c.W0.data(), path_)), eng_(*eng_owner_), dm_(c.dm), body_(c.body),
        task_(c.task), finder_(p_, task_, path_, body::registry().at(p_.body_model).bounds(body_config(p_))), man_(c.man),
        ep_(c.ep), act_dt_(obs_ ? obs_->activity_interval() : 0.0) {
    eng_.set_replay_draws(&c.replay_draws);
    eng_.set_disruption_draws(&c.disruption_draws);
    eng_.set_stop(stop_);
  }

  Engine& engine() override { return eng_; }
  double now() const override { return t_; }
  void begin_trial(int trial) override {
    finder_.set_trial(trial);
    path_.clear();
    path_.push(knot_of(t_, *body_));
    if (trial == 1) eng_.start(t_);
    else eng_.trial_reset();
    explore_ = 0;
    next_decision_ = p_.decision_interval;
  }
  // Exploration runs in segments up to the next decision or the time-out; a goal entry or a
  // sonar crossing located inside one ends it there. The tests are those at the segment's end.
  Probe probe() override {
    const int trial = ep_.trial();
    const double seg_end = std::min(next_decision_, task_.timeout());
    const double t1 = t_ + (seg_end - explore_);
    look_ahead(t1, nullptr, 0);
    const Located ev = finder_.find(t_, t1);
    const double t_stop = ev.kind == Event::none ? t1 : ev.t;
    const double seg_start = t_;
    advance_recording(trial, t_stop, 0);
    if (stopped()) return {false, false, false, true};
    record_poses(trial, t_, t_stop, 0);
    feed_pins(t_, t_stop, [&](double) { return p_.speed; });
    explore_ += t_stop - t_;
    t_ = t_stop;
    forward_events();
    if (ev.kind != Event::none) roll_back(ev.t);
    if (t_stop > seg_start + kExploredTol) ep_.explored();
    return {ev.kind == Event::goal, explore_ >= task_.timeout() - kExploredTol, ev.kind == Event::wall, false};
  }
  // The decision at the segment's end.
  void explore() override {
    const Decision d = dm_.decide(eng_.ytilde(), body_->pose().theta, explore_);
    ep_.decide(d);
    if (ep_.steered()) ep_.steer({t_, explore_, body_->pose(), rates_now(), d.target, d.magnitude, d.random_walk});
    if (p_.exploration_y == model::ExplorationY::sample) eng_.set_held_y(dm_.y());
    next_decision_ += p_.decision_interval;
    path_.trim_before(t_);
  }
  bool reward_period() override {
    goal();
    return !stopped();  // (mid-reward: the trial is not finished)
  }
  bool manoeuvre() override {
    wall(ep_.trial());
    return !stopped();
  }
  const TrialRecord& end_trial() override {
    eng_.check_finite(("end of trial " + std::to_string(ep_.trial())).c_str());
    return ep_.finish(explore_, explore_);
  }

 private:
  bool stopped() const { return stop_requested(stop_); }
  void forward_events() { ep_.forward(eng_.events()); }

  // The pinning diagnostic over the path's knots in (from, to]; speed(t) is the commanded speed.
  template <class Speed>
  void feed_pins(double from, double to, Speed speed) {
    const auto& ks = path_.knots();
    for (std::size_t i = 1; i < ks.size(); ++i) {
      if (ks[i].t <= from + kKnotTol || ks[i - 1].t < from - kKnotTol) continue;
      if (ks[i].t > to + kKnotTol) break;
      const double h = ks[i].t - ks[i - 1].t;
      ep_.moved(ks[i].t, h, speed(ks[i - 1].t), std::hypot(ks[i].x - ks[i - 1].x, ks[i].y - ks[i - 1].y));
    }
  }

  void record_poses(int trial, double from, double to, int reward) {
    if (!obs_ || !obs_->wants_poses()) return;
    for (double s = std::ceil(from / kPoseDt - 1e-9) * kPoseDt; s <= to + kKnotTol; s += kPoseDt)
      if (s > last_pose_t_ + 1e-9) {
        obs_->pose(spec_, trial, s, path_.pose_at(s), reward);
        last_pose_t_ = s;
      }
  }

  // Drive the body from t_ to t1 with the heading controller (or the manoeuvre), one physics
  // step at a time, appending knots and keeping snapshots for a rollback.
  void look_ahead(double t1, const Manoeuvre* m, double m_start) {
    snaps_.clear();
    double tb = t_;
    while (tb < t1 - 1e-12) {
      double v = p_.speed, w = 0, h = std::min(p_.physics_dt, t1 - tb);
      if (m) {
        double next = 0;
        m->command(tb - m_start, v, w, next);
        h = std::max(std::min(h, m_start + next - tb), 1e-9);
      } else {
        w = heading_command(p_, ep_.target(), body_->pose().theta);
      }
      body_->command(v, w);
      snaps_.push_back({tb, v, w, body_->save()});
      body_->step(h);
      tb += h;
      path_.push(knot_of(tb, *body_));
    }
  }

  // Roll the body back to time te inside the last look-ahead and cut the path there.
  void roll_back(double te) {
    std::size_t k = 0;
    while (k + 1 < snaps_.size() && snaps_[k + 1].t <= te) ++k;
    const Snap& s = snaps_[k];
    body_->restore(s.state);
    body_->command(s.v, s.w);
    if (te - s.t > 1e-12) body_->step(te - s.t);
    path_.truncate_from(te);
    path_.push(knot_of(te, *body_));
  }

  void advance_engine(double target) {
    while (eng_.t() < target - 1e-12) {
      eng_.advance(target, target);
      if (stopped()) return;
    }
  }

  // Activity: sample times k * interval of the experiment clock. The engine is advanced to each
  // sample time with the same horizon as without recording, so it interpolates inside its steps
  // and the step sequence (and every result) is unchanged.
  double act_time() const { return double(act_k_) * act_dt_; }
  // Recording, and the engine has reached the next sample time.
  bool act_due() const {
    const double s = act_time();
    return act_dt_ > 0 && eng_.t() >= s - 1e-12 * std::max(1.0, s);
  }
  // The place-cell rates now (in rates_).
  const double* rates_now() {
    net_.rate(eng_.state() + net_.layout().I, rates_.data());
    return rates_.data();
  }
  void emit_activity(int trial, int reward) {
    ActivitySample a;
    a.t = eng_.t();
    a.pose = path_.pose_at(a.t);
    a.reward = reward;
    const double* yt = eng_.ytilde();
    a.rates = rates_now();
    net_.population_vector(yt, a.action_angle, a.action_magnitude);
    obs_->activity(spec_, trial, a);
    ++act_k_;
  }
  // advance_engine(target), stopping at the sample times on the way.
  void advance_recording(int trial, double target, int reward) {
    if (!(act_dt_ > 0)) return advance_engine(target);
    while (eng_.t() < target - 1e-12) {
      eng_.advance(std::min(act_time(), target), target);
      if (stopped()) return;
      if (act_due()) emit_activity(trial, reward);
    }
  }

  void goal() {
    const int trial = ep_.trial();
    ep_.goal(t_, eng_);
    body_->command(0, 0);
    // The robot stops; the pose is held for the reward period.
    HermitePath::Knot k = path_.knots().back();
    k.dx = k.dy = k.dtheta = 0;
    path_.clear();
    path_.push(k);
    const double t_on = t_;
    k.t = t_on + p_.reward_duration + 1.0;
    path_.push(k);
    eng_.begin_reward();
    const double t_end = t_on + p_.reward_duration;
    while (eng_.phase() == Phase::goal) {
      const double s = act_dt_ > 0 ? std::min(act_time(), t_end) : t_end;
      eng_.advance(s, t_end);
      if (stopped()) return;
      if (act_due()) emit_activity(trial, eng_.phase() == Phase::goal ? 1 : 0);
    }
    ep_.reward_done(eng_);
    record_poses(trial, t_on, eng_.t(), 1);
    t_ = eng_.t();
    forward_events();
  }

  void wall(int trial) {
    eng_.begin_wall();
    forward_events();
    const double t0 = t_, t1 = t_ + man_.turn_until;
    look_ahead(t1, &man_, t0);
    advance_recording(trial, t1, -1);
    if (stopped()) return;
    if (eng_.phase() == Phase::hold) eng_.end_hold();
    record_poses(trial, t0, t1, -1);
    feed_pins(t0, t1, [&](double t) { return man_.speed_at(t - t0); });
    t_ = t1;
    forward_events();
    ep_.after_wall(body_->pose().theta);
    path_.trim_before(t_);
  }

  struct Snap {
    double t, v, w;
    std::vector<double> state;
  };

  const model::Params& p_;
  const ExperimentSpec& spec_;
  ExperimentObserver* obs_;
  const std::atomic<bool>* stop_;
  const model::Network& net_;
  HermitePath path_;
  std::unique_ptr<ContinuousEngine> eng_owner_;
  ContinuousEngine& eng_;
  DecisionMaker& dm_;
  std::unique_ptr<body::Body>& body_;
  const Task& task_;
  EventFinder finder_;
  const Manoeuvre& man_;
  Episode& ep_;
  std::vector<Snap> snaps_;
  double t_ = 0;
  double explore_ = 0, next_decision_ = 0;  // the trial's exploration clock, its next decision
  double last_pose_t_ = -1;
  double act_dt_ = 0;  // activity interval (0: not recording)
  long act_k_ = 1;     // next sample: act_k_ * act_dt_
  common::Buffer<double> rates_ = common::Buffer<double>(net_.n_place());  // rates_now()
};

// ------------------------------------------------------------------------------------------
// The closed loop: the trials of one experiment on a clock, the Episode's rules in its order.

// false when interrupted (the trial is then not finished).
bool run_trial(Context& c, Clock& clock, int trial) {
  body::Pose s0 = c.task.start_pose(trial, c.starts);
  if (c.ep.steered()) {
    GoalRegion goal = c.task.goal(trial);
    if (c.obs->setup_trial(c.spec, trial, s0, goal)) c.task.set_goal(trial, goal);
  }
  c.body->reset(s0);
  c.ep.begin(trial, clock.now(), s0);
  clock.begin_trial(trial);
  clock.engine().set_trial(trial);
  c.ep.start(c.dm, clock.engine().weights());
  while (true) {
    if (c.stopped()) return false;
    const Probe pr = clock.probe();
    if (pr.interrupted) return false;
    switch (Episode::first(pr.goal, pr.timed_out, pr.wall)) {
      case Episode::Test::goal:
        return clock.reward_period();
      case Episode::Test::timeout:
        c.ep.time_out(clock.engine());
        return true;
      case Episode::Test::wall:
        if (!c.ep.wall(clock.engine())) return true;  // stuck at the wall: given up
        if (!clock.manoeuvre()) return false;
        break;
      case Episode::Test::none:
        clock.explore();
        if (c.ep.abandoned()) {
          c.ep.abandon(clock.engine());
          return true;
        }
        break;
    }
  }
}

ExperimentResult drive(Context& c, Clock& clock) {
  ExperimentResult res;
  for (int trial = 1; trial <= c.spec.trials; ++trial) {
    bool done = false;
    try {
      done = run_trial(c, clock, trial);
    } catch (const Stopped&) {  // (a poll inside one long integration or body step)
    }
    if (!done) {
      res.interrupted = true;
      break;
    }
    const TrialRecord& rec = clock.end_trial();
    res.trials.push_back(rec);
    if (c.obs) c.obs->trial_done(c.spec, rec, clock.engine().weights());
  }
  res.simulated_seconds = clock.now();
  const double* W = clock.engine().weights();
  res.W_final.assign(W, W + c.net.n_syn());
  return res;
}

}  // namespace

body::BodyConfig body_config(const model::Params& p) {
  body::BodyConfig c;
  c.arena_radius = p.arena_radius;
  c.mass = p.body_mass;
  c.wheel_track = p.wheel_track;
  c.wheel_diameter = p.wheel_diameter;
  c.max_wheel_speed = p.max_wheel_speed;
  c.sonar_offset = p.sonar_offset;
  c.sonar_max = p.sonar_max;
  c.physics_dt = p.physics_dt;
  c.box_contact = p.wall_contact == model::WallContact::box;
  return c;
}

ExperimentResult run_experiment(const model::Params& p, const ExperimentSpec& spec, ExperimentObserver* obs,
                                const std::atomic<bool>* stop) {
  Context c(p, spec, obs, stop);
  if (model::published_loop(p)) {
    CountedClock clock(c);
    return drive(c, clock);
  }
  ExactClock clock(c);
  return drive(c, clock);
}

}  // namespace revreplay::sim
