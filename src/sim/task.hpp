// The task the robot is set (docs/model.md, task geometry): the arena, the goal region of each
// trial, the start pose of each trial and the timeout. Both closed loops, the event location and
// the pinning diagnostic ask the task, never the parameters directly. Where the goal of a trial
// is comes from the registered task kind (model/task/kind.hpp: water_maze, reversal; a new task
// is one file there plus a registration line); the rest is the same for every kind.
// Start poses: trial 1 at (start.first_x, start.first_y, start.first_theta); later trials
// uniform in x in [-start.x_half, start.x_half], y in (start.y_min, start.y_max], heading in
// [0, 2 pi), drawn from the experiment's start stream (the same draws for every task).
#pragma once

#include "body/body.hpp"
#include "model/params.hpp"
#include "model/task/kind.hpp"

namespace revreplay::sim {

class Rng;

using model::task::GoalRegion;

class Task {
 public:
  explicit Task(const model::Params& p);

  // The goal of trial n (1-based): the task kind's, or from trial `from` on one set by set_goal
  // (an outside agent's, ExperimentObserver::setup_trial).
  GoalRegion goal(int trial) const { return set_ && trial >= set_from_ ? set_goal_ : kind_.goal(p_, trial); }
  void set_goal(int from, const GoalRegion& g) { set_ = true, set_from_ = from, set_goal_ = g; }
  // Whether trial n's goal differs from the first trial's (the goal_moved event is the first
  // trial for which it does).
  bool moved(int trial) const;
  bool in_goal(int trial, double x, double y) const;
  // Goal witness: max(|x - gx|, |y - gy|) - half width (negative inside), 1-Lipschitz in position.
  double goal_witness(int trial, const body::Pose& q) const;
  body::Pose start_pose(int trial, Rng& rng) const;
  double timeout() const { return p_.timeout; }

 private:
  const model::Params p_;  // a copy: a Task may outlive the parameters it was built from
  const model::task::Kind& kind_;
  bool set_ = false;
  int set_from_ = 0;
  GoalRegion set_goal_;
};

}  // namespace revreplay::sim
