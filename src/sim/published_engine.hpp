// The published engine: the protocol (sim/protocol.hpp) on the published 10 ms stepping scheme
// (model/published_stepper.hpp), on the counted clock. What each of its calls does to the
// network is the published code's (docs/model.md §N3); the protocol decides which call comes
// when (the closed loop, sim/closed_loop.cpp, or a trajectory's reward column, row()).
//
//   explore(pose)        one exploration iteration; the path records the cell nearest the pose
//   begin_reward(t)      the onset: the tag T = tag sgn(e'), the plan from the path
//   reward_iteration(t)  one reward iteration (R = +1) with the plan's injection of that
//                        iteration; on the last one (t_r > reward.goal_duration) psi, e reset
//   wall(t)              round(wall.duration / dt) updates of W with R = -1 and e frozen, then
//                        psi, e reset; the network holds until end_hold(t)
//   reset(t, why)        psi, e reset (a timeout, a robot stuck at the wall)
//   trial_reset()        between trials (trial.reset)
#pragma once

#include <array>
#include <vector>

#include "model/published_stepper.hpp"
#include "model/network.hpp"
#include "sim/protocol.hpp"

namespace revreplay::sim {

class PublishedEngine {
 public:
  PublishedEngine(const model::Network& net, const double* W0);

  Phase phase() const { return proto_.phase(); }
  const Protocol& protocol() const { return proto_; }
  std::vector<EngineEvent>& events() { return proto_.events(); }
  void set_replay_draws(model::replay::Draws* draws) { proto_.set_replay_draws(draws); }
  const model::PublishedStepper& stepper() const { return st_; }

  // `y`: the decision's action values replacing the heading code (learn.exploration_y = sample),
  // or nullptr. Ignored unless learn.exploration_y = sample.
  void explore(double px, double py, double theta, const double* y = nullptr);
  void begin_reward(double t);
  void reward_iteration(double t);
  void wall(double t);
  void end_hold(double t);
  void reset(double t, const char* why);
  void trial_reset();
  // One row of a trajectory (t, pose, reward column; docs/cli.md `trace`): the transitions
  // Protocol::on_signal asks for, then the iteration: exploration (0), reward (+1, whatever the
  // phase: the counter counts the +1 rows), none (-1: the network is frozen at the wall).
  void row(double t, double px, double py, double theta, int reward, const double* y = nullptr);

  void check_finite(int trial) const { st_.check_finite(trial); }

 private:
  const double* injection(int segment);

  const model::Network& net_;
  const model::Params& p_;
  model::PublishedStepper st_;
  Protocol proto_;
  const bool sample_mode_;
  const int wall_updates_;
  int input_seg_ = -1;  // the segment whose place input cell_input_ holds (this period)
  std::array<double, model::kPlace> cell_input_{};
};

}  // namespace revreplay::sim
