// The published engine (sim/engine.hpp): the protocol (sim/protocol.hpp) on the published 10 ms
// stepping scheme (model/published_stepper.hpp), on the counted clock. What each of its calls
// does to the network is the published code's (docs/model.md §N3); the protocol decides which
// call comes when (the closed loop, sim/closed_loop.cpp, or a trajectory's reward column, row()).
// Every call acts at the time set_time() gave (the driver's clock: it only stamps the events).
//
//   explore(pose)        one exploration iteration; the path records the cell nearest the pose
//   begin_reward()       the onset: the tag T = tag sgn(e'), the plan from the path
//   reward_iteration()   one reward iteration (R = +1) with the plan's injection of that
//                        iteration; on the last one (t_r > reward.goal_duration) psi, e reset
//   begin_wall()         round(wall.duration / dt) updates of W with R = -1 and e frozen, then
//                        psi, e reset; the network holds until end_hold()
//   reset(why)           psi, e reset (a timeout, a robot stuck at the wall)
//   trial_reset()        between trials (trial.reset)
#pragma once

#include <array>
#include <string>
#include <vector>

#include "common/buffer.hpp"
#include "model/network.hpp"
#include "model/published_stepper.hpp"
#include "sim/engine.hpp"

namespace revreplay::sim {

class PublishedEngine final : public Engine {
 public:
  PublishedEngine(const model::Network& net, const double* W0);

  const model::PublishedStepper& stepper() const { return st_; }
  void set_time(double t) { t_ = t; }

  // One exploration iteration at a pose (with learn.exploration_y = sample the held y replaces
  // the heading code).
  void explore(double px, double py, double theta);
  void reward_iteration();
  // One row of a trajectory (t, pose, reward column; docs/cli.md `trace`): the transitions
  // Protocol::on_signal asks for, then the iteration: exploration (0), reward (+1, whatever the
  // phase: the counter counts the +1 rows), none (-1: the network is frozen at the wall).
  void row(double t, double px, double py, double theta, int reward);

  void begin_reward() override;
  void begin_wall() override;
  void end_hold() override;
  void reset(const char* why) override;
  void trial_reset() override;
  void set_held_y(const double* y) override;

  const double* ytilde() override { return st_.ytilde(); }
  const double* rates() override { return st_.x(); }
  const Observation& observe() override;
  const double* weights() override { return st_.W(); }
  const double* eligibility() override;
  integrate::Stats stats() const override { return stats_; }
  std::string integrator_name() const override { return "euler-published"; }
  void check_finite(int trial) const { st_.check_finite(trial); }

 private:
  const double* injection(int segment);

  const model::Network& net_;
  const model::Params& p_;
  model::PublishedStepper st_;
  const bool sample_mode_;
  const int wall_updates_;
  double t_ = 0;
  int input_seg_ = -1;  // the segment whose place input cell_input_ holds (this period)
  std::vector<double> e_;  // eligibility()
  common::Buffer<double> cell_input_;
  common::Buffer<double> held_y_;
  Observation obs_;
  integrate::Stats stats_;  // iterations (steps = right-hand sides)
};

}  // namespace revreplay::sim
