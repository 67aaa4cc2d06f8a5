#include "sim/protocol.hpp"

#include <algorithm>
#include <cmath>

namespace revreplay::sim {

const char* phase_name(Phase p) {
  switch (p) {
    case Phase::explore: return "explore";
    case Phase::goal: return "goal";
    case Phase::wall_running: return "wall_running";
    case Phase::hold: return "hold";
  }
  return "?";
}

Protocol::Protocol(const model::Params& p)
    : p_(p), mech_(model::replay::mechanism(p)), replay_on_(model::replay::replay_on(p)),
      lambda_goal_((replay_on_ || p.recurrent_without_replay) ? 1.0 : 0.0) {
  set_explore();
}

model::Rule Protocol::supervised_rule() const {
  return p_.replay_target == model::ReplayTarget::absolute ? model::Rule::replay_absolute : model::Rule::replay_difference;
}

void Protocol::set_explore() {
  phase_ = Phase::explore;
  drive_ = PhaseDrive{};
  t_inj_on_ = t_inj_off_ = t_end_ = kInf;
  injecting_ = false;
}

// ------------------------------------------------------------------------------------------
// Transitions

void Protocol::begin_reward(double t) {
  phase_ = Phase::goal;
  t_on_ = t;
  t_r_ = 0.0;
  window_k_ = 0;
  injecting_ = false;
  plan_.clear();
  if (replay_on_) mech_.plan(p_, path_, draws_, plan_);
  decide_disruption();
  seg_ = 0;
  schedule_segment();
  t_end_ = t + p_.reward_duration;
  drive_ = PhaseDrive{};
  drive_.reward = 1.0;
  drive_.lambda = lambda_goal_;
  drive_.input = Input::none;
  drive_.rule = goal_rule(false);
  log(t, "reward_on");
  if (disrupted_) log(t, "replay_disrupted");
}

// One uniform per reward onset, drawn whatever p, the trial and the mechanism (so a seed gives
// the same uniforms at every p: the visits disrupted at p1 < p2 are a subset of those at p2).
void Protocol::decide_disruption() {
  ++onsets_;
  disrupted_ = false;
  if (!disruption_draws_) return;
  const double u = disruption_draws_->uniform();
  const long trial = trial_ > 0 ? trial_ : onsets_;
  const bool in_range = trial >= p_.disruption_first && (p_.disruption_last == 0 || trial <= p_.disruption_last);
  disrupted_ = replay_on_ && in_range && u < p_.replay_disruption;
  if (disrupted_) ++disruptions_;
}

void Protocol::begin_wall(double t) {
  log(t, "wall");
  set_explore();  // the table's wall rows differ from exploration only in these fields
  if (p_.wall_network == model::WallNetwork::running) {
    phase_ = Phase::wall_running;
    drive_.reward = -1.0;
    t_end_ = t + p_.wall_reward_duration;
    return;
  }
  phase_ = Phase::hold;
  drive_.input = Input::none;
  drive_.frozen = true;
}

void Protocol::end_hold(double t) {
  if (phase_ != Phase::hold) return;
  set_explore();
  log(t, "wall_end");
}

void Protocol::reset(double t, const char* why) {
  path_.clear();
  if (why) log(t, why);
}

void Protocol::trial_reset() {
  set_explore();
  path_.clear();
}

SignalActions Protocol::on_signal(int reward) const {
  SignalActions a;
  if (reward < 0) {
    a.begin_wall = phase_ != Phase::hold && phase_ != Phase::wall_running;
    return a;
  }
  a.end_hold = phase_ == Phase::hold;
  a.begin_reward = reward > 0 && phase_ != Phase::goal;
  return a;
}

// ------------------------------------------------------------------------------------------
// Exact clock

model::Rule Protocol::goal_rule(bool injection_begun) const {
  const bool supervised = p_.goal_rule == model::GoalRule::target_throughout || injection_begun;
  return supervised ? supervised_rule() : model::Rule::explore;
}

void Protocol::injection_started(double t) {
  log(t, "replay_injection_start");
  ++injections_;
}

void Protocol::period_ended() {
  set_explore();
  ++periods_;
}

void Protocol::schedule_segment() {
  if (seg_ >= plan_.size()) {
    t_inj_on_ = t_inj_off_ = kInf;
    return;
  }
  if (disrupted_) {
    // No input: the only switch left is the rule's at the first segment's start (the paper's
    // rl_then_supervised); without it the period runs to its end in one piece, as without replay.
    const bool rule_switch = seg_ == 0 && goal_rule(false) != goal_rule(true);
    t_inj_on_ = rule_switch ? t_on_ + plan_[0].start : kInf;
    t_inj_off_ = kInf;
    return;
  }
  const model::replay::Segment& s = plan_[seg_];
  t_inj_on_ = t_on_ + s.start;
  t_inj_off_ = t_inj_on_ + s.length;
}

double Protocol::next_switch(double now) const {
  switch (phase_) {
    case Phase::goal: {
      double t = t_end_;
      if (!injecting_ && t_inj_on_ > now - 1e-12) t = std::min(t, t_inj_on_);
      if (injecting_) t = std::min(t, t_inj_off_);
      return t;
    }
    case Phase::wall_running:
      return t_end_;
    default:
      return kInf;
  }
}

// Segment seg_ begins; the first one logs the injection start and, with rl_then_supervised,
// switches to the supervised rule.
// A disrupted visit keeps the segment's times and the rule switch, without the input.
void Protocol::begin_segment(double t) {
  injecting_ = true;
  drive_.input = disrupted_ ? Input::none : Input::segment;
  if (seg_ > 0) return;
  drive_.rule = goal_rule(true);
  if (!disrupted_) injection_started(t);
}

// At the end of segment seg_: the next one at once if it starts here (back to back, to
// round-off); otherwise no input until it starts. The end of the last one is logged.
void Protocol::end_segment(double t) {
  ++seg_;
  schedule_segment();
  if (reached(t, t_inj_on_) && t < t_end_ - 1e-12) return;  // (input stays Input::segment)
  injecting_ = false;
  drive_.input = Input::none;
  if (seg_ == plan_.size() && !disrupted_) injection_ended(t);
}

Protocol::Switch Protocol::switch_at(double t) {
  if (phase_ == Phase::wall_running) {
    set_explore();
    log(t, "wall_end");
    return Switch::wall_end;
  }
  if (!injecting_ && reached(t, t_inj_on_) && t < t_end_ - 1e-12) {
    begin_segment(t);
    return Switch::segment;
  }
  if (injecting_ && reached(t, t_inj_off_)) {
    end_segment(t);
    if (injecting_ || !reached(t, t_end_)) return Switch::segment;
  }
  // reached(t, t_end_)
  period_ended();
  return Switch::period_end;
}

// ------------------------------------------------------------------------------------------
// Counted clock

Protocol::Count Protocol::count(double t) {
  Count c;
  t_r_ += p_.dt;
  const int n = plan_.size();
  const bool window = n > 0 && t_r_ > plan_[0].start && t_r_ < plan_[n - 1].start + plan_[n - 1].length;
  if (window && !injecting_ && !disrupted_) injection_started(t);
  if (!window && injecting_ && !disrupted_) injection_ended(t);
  injecting_ = window;
  c.window = window;
  if (window && !disrupted_) {
    const double mid = plan_[0].start + (double(window_k_++) + 0.5) * p_.dt;
    while (seg_ + 1 < n && mid >= plan_[seg_ + 1].start) ++seg_;
    const model::replay::Segment& s = plan_[seg_];
    if (!(seg_ + 1 < n && mid >= s.start + s.length)) c.segment = seg_;  // else between two segments
  }
  c.rule = goal_rule(replay_on_ && n > 0 && t_r_ > plan_[0].start);
  drive_.rule = c.rule;
  drive_.input = c.segment >= 0 ? Input::segment : Input::none;
  if (t_r_ > p_.reward_duration) {
    c.ends = true;
    period_ended();
  }
  return c;
}

}  // namespace revreplay::sim
