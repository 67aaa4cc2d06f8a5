#include "sim/closed_loop.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>

#include "body/arena.hpp"
#include "common/errors.hpp"
#include "sim/decision.hpp"
#include "sim/network_engine.hpp"
#include "sim/pose_source.hpp"
#include "sim/published_engine.hpp"
#include "sim/rng.hpp"
#include "sim/task.hpp"
#include "sim/trace.hpp"

namespace revreplay::sim {

using model::kAction;
using model::kSyn;

namespace {

constexpr std::uint64_t kStreamWeights = 20;
constexpr std::uint64_t kStreamStarts = 21;
constexpr std::uint64_t kStreamDecisions = 22;
constexpr std::uint64_t kStreamReplay = 23;
// Wall manoeuvres in a row without any exploration in between: the robot cannot leave the
// wall, and the trial is given up as timed out ("stuck_at_wall").
constexpr int kMaxWallStreak = 50;

double heading_command(const model::Params& p, double target, double theta) {
  return p.heading_gain * body::wrap_pi(target - theta);
}

std::unique_ptr<body::Body> make_body(const model::Params& p) {
  const body::BodyConfig cfg = body_config(p);
  return p.body_model == model::BodyModel::ode ? body::make_ode_body(cfg) : body::make_kinematic_body(cfg);
}

std::vector<double> initial_weights(const model::Params& p, const model::Network& net, const ExperimentSpec& spec) {
  if (spec.initial_weights) return *spec.initial_weights;
  Rng rng(spec.seed, {spec.shared_condition, std::uint64_t(spec.index), kStreamWeights});
  std::vector<double> W(kSyn);
  for (int i = 0; i < kAction; ++i)
    for (int j = 0; j < model::kPlace; ++j) W[std::size_t(j) * kAction + i] = rng.uniform();
  net.normalise_weights(W.data(), true);
  (void)p;
  return W;
}

// The shuffled replay's stream: per condition, like the decisions' noise.
Rng replay_stream(const ExperimentSpec& spec) { return Rng(spec.seed, {spec.condition, std::uint64_t(spec.index), kStreamReplay}); }

// Per-trial statistics of the decisions.
struct DecisionStats {
  int n = 0, walk = 0;
  double magnitude = 0;
  void add(const Decision& d) {
    ++n;
    walk += d.random_walk ? 1 : 0;
    magnitude += d.magnitude;
  }
  void fill(TrialRecord& r) const {
    r.random_walk_fraction = n ? double(walk) / n : 0.0;
    r.mean_action_magnitude = n ? magnitude / n : 0.0;
  }
};

// The wall manoeuvre's commands: back up, then turn anticlockwise (docs/model.md §N1).
struct Manoeuvre {
  double backup_time, turn_until, backup_speed, turn_rate;
  explicit Manoeuvre(const model::Params& p)
      : backup_time(p.backup_time), turn_until(p.wall_turn_until), backup_speed(p.backup_speed), turn_rate(p.wall_turn_rate) {}
  // Command at time s after the detection, and the time of the next command change.
  void command(double s, double& v, double& w, double& next) const {
    if (s < backup_time - 1e-9) {  // a tie at the switch (round-off) belongs to the turn
      v = -backup_speed;
      w = 0;
      next = backup_time;
    } else {
      v = 0;
      w = turn_rate;
      next = turn_until;
    }
  }
};

}  // namespace

void PinDetector::reset() {
  pieces_.clear();
  head_ = 0;
  t_first_ = -1;
  cmd_ = moved_ = pinned_ = 0;
  pinned_until_ = -1e300;
  in_episode_ = false;
}

bool PinDetector::add(double t, double dt, double commanded_speed, double moved) {
  if (!(dt > 0)) return false;
  if (t_first_ < 0) t_first_ = t - dt;
  pieces_.push_back({t - dt, t, std::fabs(commanded_speed) * dt, moved});
  cmd_ += pieces_.back().cmd;
  moved_ += moved;
  while (head_ < pieces_.size() && pieces_[head_].t1 <= t - kWindow + 1e-12) {
    cmd_ -= pieces_[head_].cmd;
    moved_ -= pieces_[head_].moved;
    ++head_;
  }
  if (head_ > 4096) {  // compact
    pieces_.erase(pieces_.begin(), pieces_.begin() + std::ptrdiff_t(head_));
    head_ = 0;
  }
  const bool full = t - t_first_ >= kWindow - 1e-9;
  const bool pinned = full && cmd_ > 1e-9 && moved_ < kFraction * cmd_;
  bool started = false;
  if (pinned) {
    pinned_ += t - std::max(t - kWindow, pinned_until_);
    pinned_until_ = t;
    started = !in_episode_;
  }
  in_episode_ = pinned;
  return started;
}

namespace {

bool stop_requested(const std::atomic<bool>* stop) { return stop && stop->load(std::memory_order_relaxed); }

// An engine's events (its protocol's log) to the observer, then cleared.
void forward_events(std::vector<EngineEvent>& events, ExperimentObserver* obs, const ExperimentSpec& spec, int trial) {
  if (obs)
    for (const auto& e : events) obs->event(spec, trial, e.t, e.name);
  events.clear();
}

// An outside agent's target heading (ExperimentObserver::decide), wrapped into [0, 2pi); the
// network's when the agent returns NaN.
double outside_target(ExperimentObserver& obs, const ExperimentSpec& spec, int trial, const DecisionPoint& d, double own) {
  const double h = obs.decide(spec, trial, d);
  if (!std::isfinite(h)) return own;
  double w = std::fmod(h, 2 * std::numbers::pi);
  if (w < 0) w += 2 * std::numbers::pi;
  return w;
}

// ------------------------------------------------------------------------------------------
// Reference protocol: the published 10 ms loop on the published engine (sim/published_engine.hpp).
// One iteration (docs/model.md §N8.1): the goal test (the reward period follows), the timeout
// test, the sonar test (the wall manoeuvre follows), the network step, a decision when due, the
// move.
class ReferenceLoop {
 public:
  ReferenceLoop(const model::Params& p, const ExperimentSpec& spec, ExperimentObserver* obs, const std::atomic<bool>* stop)
      : p_(p), spec_(spec), obs_(obs), stop_(stop), net_(p), W0_(initial_weights(p, net_, spec)), eng_(net_, W0_.data()),
        replay_draws_(replay_stream(spec)),
        starts_(spec.seed, {spec.shared_condition, std::uint64_t(spec.index), kStreamStarts}),
        drng_(spec.seed, {spec.condition, std::uint64_t(spec.index), kStreamDecisions}), dm_(net_, drng_),
        body_(make_body(p)), man_(p), task_(p), dt_(p.dt), rdt_(p.robot_time_per_iteration),
        decision_dt_(p.decision_clock == model::DecisionClock::robot ? rdt_ : dt_),
        per_decision_(std::max(1L, std::lround(p.decision_interval / decision_dt_))),
        timeout_iters_(std::lround(task_.timeout() / dt_)),
        sample_mode_(p.exploration_y == model::ExplorationY::sample), poses_(obs && obs->wants_poses()),
        act_dt_(obs ? obs->activity_interval() : 0.0), held_(kAction, 0.0) {
    eng_.set_replay_draws(&replay_draws_);
  }

  ExperimentResult run() {
    for (int trial = 1; trial <= spec_.trials; ++trial) {
      TrialRecord rec;
      if (!run_trial(trial, rec)) {
        res_.interrupted = true;
        return res_;
      }
      eng_.check_finite(trial);
      eng_.trial_reset();
      res_.trials.push_back(rec);
      if (obs_) obs_->trial_done(spec_, rec, W());
    }
    res_.simulated_seconds = robot_clock_;
    res_.W_final.assign(W(), W() + kSyn);
    return res_;
  }

 private:
  // The trial in progress.
  struct Trial {
    int n = 0;
    double target = 0;  // target heading
    long it = 0;        // exploration iterations (the trial's network clock)
    int wall_streak = 0;
    double robot = 0;   // robot seconds of exploration
    DecisionStats ds;
    PinDetector pins;
  };

  bool stopped() const { return stop_requested(stop_); }
  const double* W() const { return eng_.stepper().W(); }
  void forward_events(int trial) { sim::forward_events(eng_.events(), obs_, spec_, trial); }

  // false when interrupted (the trial is then not finished).
  bool run_trial(int trial, TrialRecord& rec) {
    const body::Pose s0 = task_.start_pose(trial, starts_);
    body_->reset(s0);
    if (obs_ && trial > 1 && task_.moved(trial) && !task_.moved(trial - 1)) obs_->event(spec_, trial, robot_clock_, "goal_moved");
    Trial t;
    t.n = trial;
    t.target = s0.theta;
    dm_.start_trial(t.target);
    if (obs_) obs_->trial_start(spec_, trial, W());
    rec.experiment = spec_.index;
    rec.trial = trial;
    rec.goal_x = task_.goal(trial).x, rec.goal_y = task_.goal(trial).y;  // where the task put it
    while (true) {
      if (stopped()) return false;
      const body::Pose q = body_->pose();
      if (task_.in_goal(trial, q.x, q.y)) {  // goal test (wins over a wall)
        if (!reward_period(t, q, rec)) return false;
        break;
      }
      if (t.it >= timeout_iters_) {  // timeout test
        rec.timed_out = true;
        eng_.reset(robot_clock_, "timeout");
        forward_events(trial);
        break;
      }
      if (body_->sonar() < p_.sonar_threshold) {  // sonar test: the wall manoeuvre
        if (++t.wall_streak > kMaxWallStreak) {     // never leaves the wall: give up the trial
          rec.timed_out = true;
          eng_.reset(robot_clock_, "stuck_at_wall");
          forward_events(trial);
          break;
        }
        ++rec.wall_hits;
        if (!wall_manoeuvre(t)) return false;
        continue;
      }
      explore_step(t, q);
    }
    rec.time_to_goal = rec.timed_out ? task_.timeout() : double(t.it) * dt_;
    rec.robot_time = t.robot;
    rec.pinned_s = t.pins.pinned_seconds();
    t.ds.fill(rec);
    return true;
  }

  // R = +1 until the stepper ends the period (reset); the robot stands (or drives on, with
  // protocol.reward_motion = driving: the stepper reads no pose in this period).
  bool reward_period(Trial& t, const body::Pose& q, TrialRecord& rec) {
    const bool drive = p_.reward_motion == model::RewardMotion::driving;
    if (!drive) body_->command(0, 0);
    if (obs_) obs_->event(spec_, t.n, robot_clock_, "goal");
    body::Pose r = q;
    const long injections = eng_.protocol().injections();
    eng_.begin_reward(robot_clock_);
    do {
      eng_.reward_iteration(robot_clock_);
      forward_events(t.n);
      robot_clock_ += rdt_;
      if (drive) {
        body_->command(p_.speed, heading_command(p_, t.target, r.theta));
        body_->step(rdt_);
        r = body_->pose();
      }
      if (poses_) obs_->pose(spec_, t.n, robot_clock_, r, 1);
      sample(t.n, r, 1);
    } while (eng_.phase() == Phase::goal && !stopped());
    rec.replays += int(eng_.protocol().injections() - injections);
    return !stopped();
  }

  // The 50 frozen R = -1 updates, then e and psi reset; the robot backs up and turns with the
  // network frozen; afterwards the target is the new heading (docs/model.md §N8.4).
  bool wall_manoeuvre(Trial& t) {
    eng_.wall(robot_clock_);
    forward_events(t.n);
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
      moved(t, before, h, v);
      if (poses_) obs_->pose(spec_, t.n, robot_clock_, body_->pose(), -1);
      sample(t.n, body_->pose(), -1);
    }
    if (stopped()) return false;
    eng_.end_hold(robot_clock_);
    forward_events(t.n);
    t.target = body_->pose().theta;
    return true;
  }

  // The network step on the current pose, a decision when due (on the y~ just computed), the move.
  void explore_step(Trial& t, const body::Pose& q) {
    eng_.explore(q.x, q.y, q.theta, held_.data());
    ++t.it;
    t.wall_streak = 0;
    if (t.it % per_decision_ == 0) {
      const Decision d = dm_.decide(eng_.stepper().ytilde(), q.theta, double(t.it) * decision_dt_);
      t.ds.add(d);
      t.target = d.target;
      if (obs_ && obs_->wants_decisions())
        t.target = outside_target(*obs_, spec_, t.n, {robot_clock_, double(t.it) * dt_, q, eng_.stepper().x(), d.target, d.magnitude, d.random_walk},
                                  t.target);
      if (sample_mode_) std::copy(dm_.y(), dm_.y() + kAction, held_.begin());
    }
    body_->command(p_.speed, heading_command(p_, t.target, q.theta));
    body_->step(rdt_);
    robot_clock_ += rdt_;
    t.robot += rdt_;
    moved(t, q, rdt_, p_.speed);
    if (poses_) obs_->pose(spec_, t.n, robot_clock_, body_->pose(), 0);
    sample(t.n, body_->pose(), 0);
  }

  void moved(Trial& t, const body::Pose& a, double h, double v) {
    const body::Pose b = body_->pose();
    if (t.pins.add(robot_clock_, h, v, std::hypot(b.x - a.x, b.y - a.y)) && obs_) obs_->event(spec_, t.n, robot_clock_, "pinned");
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
  const model::Network net_;
  const std::vector<double> W0_;
  PublishedEngine eng_;
  ReplayDraws replay_draws_;
  Rng starts_, drng_;
  DecisionMaker dm_;
  std::unique_ptr<body::Body> body_;
  const Manoeuvre man_;
  const Task task_;
  const double dt_, rdt_, decision_dt_;  // decisions on network-iteration or robot time (protocol.decision_clock)
  const long per_decision_, timeout_iters_;
  const bool sample_mode_, poses_;
  const double act_dt_;
  long act_k_ = 1;
  std::vector<double> held_;
  double robot_clock_ = 0;
  ExperimentResult res_;
};

ExperimentResult run_reference(const model::Params& p, const ExperimentSpec& spec, ExperimentObserver* obs,
                               const std::atomic<bool>* stop) {
  ReferenceLoop loop(p, spec, obs, stop);
  return loop.run();
}

// ------------------------------------------------------------------------------------------
// Continuous protocol.

enum class Event { none, goal, wall };

struct Located {
  Event kind = Event::none;
  double t = 0;
};

// Earliest falling crossing of the goal or sonar witness on the path over [t0, t1]. A witness
// with |dg/dt| <= L cannot reach 0 and return inside [a, b] if min(g(a), g(b)) > L (b - a) / 2,
// so intervals are split until that bound excludes a root or a sign change brackets one.
class EventFinder {
 public:
  EventFinder(const model::Params& p, const Task& task, const HermitePath& path) : p_(p), task_(task), path_(path) {
    const double v = p.max_wheel_speed;
    const double w = 2.0 * p.max_wheel_speed / p.wheel_track;
    L_goal_ = v * 1.05;
    L_sonar_ = (v + w * (p.sonar_offset + p.sonar_max)) * 1.05;
  }

  void set_trial(int trial) { trial_ = trial; }
  double goal(double t) const { return task_.goal_witness(trial_, path_.pose_at(t)); }
  double sonar(double t) const {
    return body::sonar_range(path_.pose_at(t), p_.arena_radius, p_.sonar_offset, p_.sonar_max) - p_.sonar_threshold;
  }

  Located find(double t0, double t1) const {
    Located out;
    if (goal(t0) <= 0) return {Event::goal, t0};
    if (sonar(t0) <= 0) return {Event::wall, t0};
    // Knot intervals of the path inside [t0, t1].
    std::vector<double> cuts{t0};
    for (const auto& k : path_.knots())
      if (k.t > t0 && k.t < t1) cuts.push_back(k.t);
    cuts.push_back(t1);
    for (std::size_t i = 0; i + 1 < cuts.size(); ++i) {
      const double a = cuts[i], b = cuts[i + 1];
      const double tg = first_root([this](double t) { return goal(t); }, a, b, L_goal_, 0);
      const double ts = first_root([this](double t) { return sonar(t); }, a, b, L_sonar_, 0);
      if (tg < kNone || ts < kNone) {
        if (tg <= ts) return {Event::goal, tg};  // the goal wins a tie
        return {Event::wall, ts};
      }
    }
    return out;
  }

 private:
  static constexpr double kNone = std::numeric_limits<double>::infinity();

  template <class G>
  double first_root(G g, double a, double b, double L, int depth) const {
    const double ga = g(a), gb = g(b);
    if (ga > 0 && gb <= 0) return bisect(g, a, b);
    if (std::min(ga, gb) > L * (b - a) / 2 || depth > 40 || b - a < 1e-9) return kNone;
    const double m = 0.5 * (a + b);
    const double left = first_root(g, a, m, L, depth + 1);
    if (left < kNone) return left;
    return first_root(g, m, b, L, depth + 1);
  }

  template <class G>
  double bisect(G g, double a, double b) const {
    for (int i = 0; i < 100 && b - a > 1e-12; ++i) {
      const double m = 0.5 * (a + b);
      if (g(m) > 0) a = m;
      else b = m;
    }
    return b;  // first time with g <= 0 (to 1e-12 s)
  }

  const model::Params& p_;
  const Task& task_;
  const HermitePath& path_;
  int trial_ = 1;
  double L_goal_, L_sonar_;
};

HermitePath::Knot knot_of(double t, const body::Body& b) {
  const body::Pose q = b.pose();
  const body::Twist w = b.twist();
  return {t, q.x, q.y, q.theta, w.vx, w.vy, w.omega};
}

class ContinuousLoop {
 public:
  ContinuousLoop(const model::Params& p, const ExperimentSpec& spec, ExperimentObserver* obs, const std::atomic<bool>* stop)
      : p_(p), spec_(spec), obs_(obs), stop_(stop), net_(p), W0_(initial_weights(p, net_, spec)),
        eng_(net_, W0_.data(), path_), starts_(spec.seed, {spec.shared_condition, std::uint64_t(spec.index), kStreamStarts}),
        drng_(spec.seed, {spec.condition, std::uint64_t(spec.index), kStreamDecisions}), dm_(net_, drng_),
        replay_draws_(replay_stream(spec)), body_(make_body(p)), task_(p), finder_(p, task_, path_), man_(p),
        act_dt_(obs ? obs->activity_interval() : 0.0) {
    eng_.set_replay_draws(&replay_draws_);
  }

  ExperimentResult run() {
    for (int trial = 1; trial <= spec_.trials; ++trial) {
      if (!run_trial(trial)) {
        res_.interrupted = true;
        break;
      }
    }
    res_.simulated_seconds = t_;
    res_.W_final.assign(eng_.weights(), eng_.weights() + kSyn);
    return res_;
  }

 private:
  bool stopped() const { return stop_requested(stop_); }
  void forward_events(int trial) { sim::forward_events(eng_.events(), obs_, spec_, trial); }

  // The pinning diagnostic over the path's knots in (from, to]; speed(t) is the commanded speed.
  template <class Speed>
  void feed_pins(int trial, double from, double to, Speed speed) {
    const auto& ks = path_.knots();
    for (std::size_t i = 1; i < ks.size(); ++i) {
      if (ks[i].t <= from + 1e-12 || ks[i - 1].t < from - 1e-12) continue;
      if (ks[i].t > to + 1e-12) break;
      const double h = ks[i].t - ks[i - 1].t;
      if (pins_.add(ks[i].t, h, speed(ks[i - 1].t), std::hypot(ks[i].x - ks[i - 1].x, ks[i].y - ks[i - 1].y)) && obs_)
        obs_->event(spec_, trial, ks[i].t, "pinned");
    }
  }

  void record_poses(int trial, double from, double to, int reward) {
    if (!obs_ || !obs_->wants_poses()) return;
    for (double s = std::ceil(from / 0.01 - 1e-9) * 0.01; s <= to + 1e-12; s += 0.01)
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
        w = heading_command(p_, target_, body_->pose().theta);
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
    const double* yt = eng_.ytilde_now();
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

  // Returns false if interrupted.
  bool run_trial(int trial) {
    const body::Pose s0 = task_.start_pose(trial, starts_);
    body_->reset(s0);
    finder_.set_trial(trial);
    if (obs_ && trial > 1 && task_.moved(trial) && !task_.moved(trial - 1)) obs_->event(spec_, trial, t_, "goal_moved");
    path_.clear();
    path_.push(knot_of(t_, *body_));
    if (trial == 1) eng_.start(t_);
    else eng_.trial_reset();
    target_ = s0.theta;
    dm_.start_trial(target_);
    if (obs_) obs_->trial_start(spec_, trial, eng_.weights());
    TrialRecord rec;
    rec.experiment = spec_.index;
    rec.trial = trial;
    rec.goal_x = task_.goal(trial).x, rec.goal_y = task_.goal(trial).y;  // where the task put it
    DecisionStats ds;
    pins_.reset();
    double explore = 0, next_decision = p_.decision_interval;
    int wall_streak = 0;
    while (true) {
      if (stopped()) return false;
      const double seg_end = std::min(next_decision, task_.timeout());
      const double t1 = t_ + (seg_end - explore);
      look_ahead(t1, nullptr, 0);
      const Located ev = finder_.find(t_, t1);
      const double t_stop = ev.kind == Event::none ? t1 : ev.t;
      const double seg_start = t_;
      advance_recording(trial, t_stop, 0);
      if (stopped()) return false;
      record_poses(trial, t_, t_stop, 0);
      feed_pins(trial, t_, t_stop, [&](double) { return p_.speed; });
      explore += t_stop - t_;
      t_ = t_stop;
      forward_events(trial);
      if (ev.kind != Event::none) roll_back(ev.t);
      if (ev.kind == Event::goal) {
        goal(trial, rec);
        if (stopped()) return false;  // mid-reward: the trial is not finished
        break;
      }
      if (ev.kind == Event::wall) {
        if (t_stop > seg_start + 1e-9) wall_streak = 0;
        if (++wall_streak > kMaxWallStreak) {  // never leaves the wall: give up the trial
          rec.timed_out = true;
          eng_.reset_psi_elig("stuck_at_wall");
          forward_events(trial);
          break;
        }
        wall(trial, rec);
        if (stopped()) return false;
        continue;
      }
      if (explore >= task_.timeout() - 1e-9) {
        rec.timed_out = true;
        eng_.reset_psi_elig("timeout");
        forward_events(trial);
        break;
      }
      const Decision d = dm_.decide(eng_.ytilde_now(), body_->pose().theta, explore);
      ds.add(d);
      target_ = d.target;
      if (obs_ && obs_->wants_decisions()) {
        target_ = outside_target(*obs_, spec_, trial, {t_, explore, body_->pose(), rates_now(), d.target, d.magnitude, d.random_walk},
                                 target_);
      }
      if (p_.exploration_y == model::ExplorationY::sample) eng_.set_held_y(dm_.y());
      next_decision += p_.decision_interval;
      path_.trim_before(t_);
    }
    eng_.check_finite(("end of trial " + std::to_string(trial)).c_str());
    rec.time_to_goal = rec.timed_out ? task_.timeout() : explore;
    rec.robot_time = explore;
    rec.pinned_s = pins_.pinned_seconds();
    ds.fill(rec);
    res_.trials.push_back(rec);
    if (obs_) obs_->trial_done(spec_, rec, eng_.weights());
    return true;
  }

  void goal(int trial, TrialRecord& rec) {
    if (obs_) obs_->event(spec_, trial, t_, "goal");
    body_->command(0, 0);
    // The robot stops; the pose is held for the reward period.
    HermitePath::Knot k = path_.knots().back();
    k.dx = k.dy = k.dtheta = 0;
    path_.clear();
    path_.push(k);
    const double t_on = t_;
    k.t = t_on + p_.reward_duration + 1.0;
    path_.push(k);
    const long injections = eng_.protocol().injections();
    eng_.begin_reward();
    const double t_end = t_on + p_.reward_duration;
    while (eng_.phase() == Phase::goal) {
      const double s = act_dt_ > 0 ? std::min(act_time(), t_end) : t_end;
      eng_.advance(s, t_end);
      if (stopped()) return;
      if (act_due()) emit_activity(trial, eng_.phase() == Phase::goal ? 1 : 0);
    }
    rec.replays += int(eng_.protocol().injections() - injections);
    record_poses(trial, t_on, eng_.t(), 1);
    t_ = eng_.t();
    forward_events(trial);
  }

  void wall(int trial, TrialRecord& rec) {
    ++rec.wall_hits;
    eng_.begin_wall();
    forward_events(trial);
    const double t0 = t_, t1 = t_ + man_.turn_until;
    look_ahead(t1, &man_, t0);
    advance_recording(trial, t1, -1);
    if (stopped()) return;
    if (eng_.phase() == Phase::hold) eng_.end_hold();
    record_poses(trial, t0, t1, -1);
    feed_pins(trial, t0, t1, [&](double t) { return t - t0 < man_.backup_time - 1e-9 ? man_.backup_speed : 0.0; });
    t_ = t1;
    forward_events(trial);
    target_ = body_->pose().theta;  // docs/model.md §N8.4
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
  const model::Network net_;
  std::vector<double> W0_;
  HermitePath path_;
  NetworkEngine eng_;
  Rng starts_, drng_;
  DecisionMaker dm_;
  ReplayDraws replay_draws_;
  std::unique_ptr<body::Body> body_;
  Task task_;
  EventFinder finder_;
  Manoeuvre man_;
  PinDetector pins_;
  std::vector<Snap> snaps_;
  double t_ = 0;
  double target_ = 0;
  double last_pose_t_ = -1;
  double act_dt_ = 0;  // activity interval (0: not recording)
  long act_k_ = 1;     // next sample: act_k_ * act_dt_
  std::array<double, model::kPlace> rates_{};  // rates_now()
  ExperimentResult res_;
};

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
  if (p.integrator == model::Integrator::euler && p.euler_scheme == model::EulerScheme::published)
    return run_reference(p, spec, obs, stop);
  ContinuousLoop loop(p, spec, obs, stop);
  return loop.run();
}

}  // namespace revreplay::sim
