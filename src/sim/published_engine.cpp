#include "sim/published_engine.hpp"

#include <algorithm>
#include <cmath>

namespace revreplay::sim {

PublishedEngine::PublishedEngine(const model::Network& net, const double* W0)
    : Engine(net.params()), net_(net), p_(net.params()), st_(net, W0),
      sample_mode_(p_.exploration_y == model::ExplorationY::sample),
      wall_updates_(int(std::lround(p_.wall_reward_duration / p_.dt))), e_(std::size_t(net.n_syn()), 0.0),
      cell_input_(net.n_place()), held_y_(net.n_action()) {}

void PublishedEngine::explore(double px, double py, double theta) {
  st_.step_pose(px, py, theta, sample_mode_ ? held_y_.data() : nullptr);
  ++stats_.steps;
  ++stats_.rhs_evals;
  proto_.visit(net_.nearest_cell(px, py));
}

void PublishedEngine::begin_reward() {
  proto_.begin_reward(t_);
  input_seg_ = -1;
  st_.freeze_tag();
}

// The place input segment `segment` of the plan injects: the last exploration pose's (the
// stepper's place input, which the reward period does not update) or a field centre's.
const double* PublishedEngine::injection(int segment) {
  if (segment < 0) return nullptr;
  const model::replay::Segment& s = proto_.plan()[segment];
  if (s.cell == model::replay::kOnsetPose) return st_.place_input();
  if (input_seg_ != segment) {  // (a field centre's input: computed once per segment)
    segment_place_input(net_, s, st_.place_input(), cell_input_.data());
    input_seg_ = segment;
  }
  return cell_input_.data();
}

void PublishedEngine::reward_iteration() {
  const PhaseDrive goal = proto_.drive();  // (the phase table's goal row: R, lambda)
  const Protocol::Count c = proto_.count(t_);
  model::StepDrive d;
  d.pose_driven = false;
  d.reward = goal.reward;
  d.lambda = goal.lambda;
  d.injection = injection(c.segment);
  d.rule = c.rule;
  st_.step(d);
  ++stats_.steps;
  ++stats_.rhs_evals;
  if (c.ends) reset("reset");
}

void PublishedEngine::begin_wall() {
  proto_.begin_wall(t_);  // hold (the published loop refuses wall.network = running)
  st_.frozen_updates(wall_updates_, -1.0);
  reset("wall_reset");
}

void PublishedEngine::end_hold() { proto_.end_hold(t_); }

void PublishedEngine::reset(const char* why) {
  st_.reset_psi_elig();
  proto_.reset(t_, why);
}

void PublishedEngine::trial_reset() {
  st_.reset_psi_elig();
  proto_.trial_reset();
  if (p_.trial_reset == model::TrialReset::all) st_.reset_activity();
}

void PublishedEngine::set_held_y(const double* y) { std::copy(y, y + net_.n_action(), held_y_.begin()); }

void PublishedEngine::row(double t, double px, double py, double theta, int reward) {
  t_ = t;
  apply_signal(reward);
  if (reward < 0) return;  // the network is frozen at the wall
  if (reward > 0) reward_iteration();
  else explore(px, py, theta);
}

const Observation& PublishedEngine::observe() {
  obs_ = {t_, st_.I(), st_.x(), st_.psi(), st_.D(), st_.F(), st_.place_input(), st_.ytilde(), st_.y()};
  return obs_;
}

const double* PublishedEngine::eligibility() {
  st_.eligibility(e_.data());
  return e_.data();
}

}  // namespace revreplay::sim
