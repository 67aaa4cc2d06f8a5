#include "sim/published_engine.hpp"

#include <cmath>

namespace revreplay::sim {

PublishedEngine::PublishedEngine(const model::Network& net, const double* W0)
    : net_(net), p_(net.params()), st_(net, W0), proto_(p_),
      sample_mode_(p_.exploration_y == model::ExplorationY::sample),
      wall_updates_(int(std::lround(p_.wall_reward_duration / p_.dt))) {}

void PublishedEngine::explore(double px, double py, double theta, const double* y) {
  st_.step_pose(px, py, theta, sample_mode_ ? y : nullptr);
  proto_.visit(net_.nearest_cell(px, py));
}

void PublishedEngine::begin_reward(double t) {
  proto_.begin_reward(t);
  input_seg_ = -1;
  st_.freeze_tag();
}

// The place input segment `segment` of the plan injects: the last exploration pose's (the
// stepper's place input, which the reward period does not update) or a field centre's.
const double* PublishedEngine::injection(int segment) {
  if (segment < 0) return nullptr;
  const int cell = proto_.plan()[segment].cell;
  if (cell == model::replay::kOnsetPose) return st_.place_input();
  if (input_seg_ != segment) {
    net_.place_input(net_.centre_x(cell), net_.centre_y(cell), cell_input_.data());
    input_seg_ = segment;
  }
  return cell_input_.data();
}

void PublishedEngine::reward_iteration(double t) {
  const PhaseDrive goal = proto_.drive();  // (the phase table's goal row: R, lambda)
  const Protocol::Count c = proto_.count(t);
  model::StepDrive d;
  d.pose_driven = false;
  d.reward = goal.reward;
  d.lambda = goal.lambda;
  d.injection = injection(c.segment);
  d.rule = c.rule;
  st_.step(d);
  if (c.ends) reset(t, "reset");
}

void PublishedEngine::wall(double t) {
  proto_.begin_wall(t);  // hold (the published loop refuses wall.network = running)
  st_.frozen_updates(wall_updates_, -1.0);
  reset(t, "wall_reset");
}

void PublishedEngine::end_hold(double t) { proto_.end_hold(t); }

void PublishedEngine::reset(double t, const char* why) {
  st_.reset_psi_elig();
  proto_.reset(t, why);
}

void PublishedEngine::trial_reset() {
  st_.reset_psi_elig();
  proto_.trial_reset();
  if (p_.trial_reset == model::TrialReset::all) st_.reset_activity();
}

void PublishedEngine::row(double t, double px, double py, double theta, int reward, const double* y) {
  const SignalActions a = proto_.on_signal(reward);
  if (a.begin_wall) wall(t);
  if (reward < 0) return;
  if (a.end_hold) end_hold(t);
  if (a.begin_reward) begin_reward(t);
  if (reward > 0) reward_iteration(t);
  else explore(px, py, theta, y);
}

}  // namespace revreplay::sim
