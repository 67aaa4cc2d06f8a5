#include "sim/episode.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>

#include "body/arena.hpp"

namespace revreplay::sim {

namespace {
// A command change at the manoeuvre's switch time (round-off) belongs to the turn.
constexpr double kSwitchTie = 1e-9;
// PinDetector: a piece ending within this of the window's start has left it; a window this short
// of full counts as full.
constexpr double kWindowEdge = 1e-12, kWindowFull = 1e-9;
// Commanded distance below which a window cannot be pinned (the robot was told to stand).
constexpr double kMinCommanded = 1e-9;
// Pieces dropped from the window before the buffer is compacted.
constexpr std::size_t kCompactAfter = 4096;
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
  while (head_ < pieces_.size() && pieces_[head_].t1 <= t - kWindow + kWindowEdge) {
    cmd_ -= pieces_[head_].cmd;
    moved_ -= pieces_[head_].moved;
    ++head_;
  }
  if (head_ > kCompactAfter) {
    pieces_.erase(pieces_.begin(), pieces_.begin() + std::ptrdiff_t(head_));
    head_ = 0;
  }
  const bool full = t - t_first_ >= kWindow - kWindowFull;
  const bool pinned = full && cmd_ > kMinCommanded && moved_ < kFraction * cmd_;
  bool started = false;
  if (pinned) {
    pinned_ += t - std::max(t - kWindow, pinned_until_);
    pinned_until_ = t;
    started = !in_episode_;
  }
  in_episode_ = pinned;
  return started;
}

Manoeuvre::Manoeuvre(const model::Params& p)
    : backup_time(p.backup_time), turn_until(p.wall_turn_until), backup_speed(p.backup_speed), turn_rate(p.wall_turn_rate) {}

void Manoeuvre::command(double s, double& v, double& w, double& next) const {
  if (s < backup_time - kSwitchTie) {
    v = -backup_speed;
    w = 0;
    next = backup_time;
  } else {
    v = 0;
    w = turn_rate;
    next = turn_until;
  }
}

double Manoeuvre::speed_at(double s) const { return s < backup_time - kSwitchTie ? backup_speed : 0.0; }

double heading_command(const model::Params& p, double target, double theta) {
  return p.heading_gain * body::wrap_pi(target - theta);
}

Episode::Episode(const model::Params& p, const ExperimentSpec& spec, ExperimentObserver* obs, const Task& task)
    : p_(p), spec_(spec), obs_(obs), task_(task) {}

void Episode::begin(int trial, double t, const body::Pose& start) {
  rec_ = TrialRecord{};
  rec_.experiment = spec_.index;
  rec_.trial = trial;
  rec_.goal_x = task_.goal(trial).x, rec_.goal_y = task_.goal(trial).y;  // where the task put it
  ds_ = Stats{};
  pins_.reset();
  streak_ = 0;
  abandoned_ = false;
  if (obs_ && trial > 1 && task_.moved(trial) && !task_.moved(trial - 1)) obs_->event(spec_, trial, t, "goal_moved");
  target_ = start.theta;
}

void Episode::start(DecisionMaker& dm, const double* W) {
  dm.start_trial(target_);
  if (obs_) obs_->trial_start(spec_, rec_.trial, W);
}

bool Episode::wall(Engine& eng) {
  if (++streak_ > kMaxWallStreak) {  // never leaves the wall: give up the trial
    rec_.timed_out = true;
    eng.reset("stuck_at_wall");
    forward(eng.events());
    return false;
  }
  ++rec_.wall_hits;
  return true;
}

void Episode::time_out(Engine& eng) {
  rec_.timed_out = true;
  eng.reset("timeout");
  forward(eng.events());
}

void Episode::abandon(Engine& eng) {
  rec_.timed_out = true;
  eng.reset("abandoned");
  forward(eng.events());
}

void Episode::goal(double t, const Engine& eng) {
  if (obs_) obs_->event(spec_, rec_.trial, t, "goal");
  injections_ = eng.protocol().injections();
  disruptions_ = eng.protocol().disruptions();
}

void Episode::decide(const Decision& d) {
  ++ds_.n;
  ds_.walk += d.random_walk ? 1 : 0;
  ds_.magnitude += d.magnitude;
  target_ = d.target;
}

// An outside agent's target heading (ExperimentObserver::decide), wrapped into [0, 2pi); the
// network's when the agent returns NaN.
void Episode::steer(const DecisionPoint& point) {
  const double h = obs_->decide(spec_, rec_.trial, point);
  abandoned_ = obs_->abandon_trial();
  if (!std::isfinite(h)) return;
  double w = std::fmod(h, 2 * std::numbers::pi);
  if (w < 0) w += 2 * std::numbers::pi;
  target_ = w;
}

void Episode::moved(double t, double h, double speed, double moved) {
  if (pins_.add(t, h, speed, moved) && obs_) obs_->event(spec_, rec_.trial, t, "pinned");
}

void Episode::forward(std::vector<EngineEvent>& events) const {
  if (obs_)
    for (const auto& e : events) obs_->event(spec_, rec_.trial, e.t, e.name);
  events.clear();
}

const TrialRecord& Episode::finish(double explore_time, double robot_time) {
  rec_.time_to_goal = rec_.timed_out ? task_.timeout() : explore_time;
  rec_.robot_time = robot_time;
  rec_.pinned_s = pins_.pinned_seconds();
  rec_.random_walk_fraction = ds_.n ? double(ds_.walk) / ds_.n : 0.0;
  rec_.mean_action_magnitude = ds_.n ? ds_.magnitude / ds_.n : 0.0;
  return rec_;
}

}  // namespace revreplay::sim
