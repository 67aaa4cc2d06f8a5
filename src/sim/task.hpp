// The task the robot is set (docs/model.md, task geometry): the arena, the goal region of each
// trial, the start pose of each trial and the timeout. Both closed loops, the event location and
// the pinning diagnostic ask the task, never the parameters directly, so a new task is one new
// case here (and its parameters in model/params):
//   water_maze  the paper's task: a hidden square goal at (goal.x, goal.y) in every trial;
//   reversal    the same until trial goal.move_after_trial, then the goal moves to
//               (goal.moved_x, goal.moved_y) for the remaining trials.
// Start poses: trial 1 at (start.first_x, start.first_y, start.first_theta); later trials
// uniform in x in [-start.x_half, start.x_half], y in (start.y_min, start.y_max], heading in
// [0, 2 pi), drawn from the experiment's start stream (the same draws for every task).
#pragma once

#include "body/body.hpp"
#include "model/params.hpp"

namespace revreplay::sim {

class Rng;

struct GoalRegion {
  double x = 0, y = 0, half_width = 0;  // a square, centre and half width (m)
};

class Task {
 public:
  explicit Task(const model::Params& p);

  model::TaskKind kind() const { return kind_; }
  // The goal of trial n (1-based).
  const GoalRegion& goal(int trial) const { return moved(trial) ? moved_ : goal_; }
  bool moved(int trial) const { return kind_ == model::TaskKind::reversal && trial > move_after_; }
  bool in_goal(int trial, double x, double y) const;
  // Goal witness: max(|x - gx|, |y - gy|) - half width (negative inside), 1-Lipschitz in position.
  double goal_witness(int trial, const body::Pose& q) const;
  body::Pose start_pose(int trial, Rng& rng) const;
  double timeout() const { return timeout_; }
  double arena_radius() const { return arena_radius_; }

 private:
  model::TaskKind kind_;
  GoalRegion goal_, moved_;
  int move_after_;
  double timeout_, arena_radius_;
  double start1_x_, start1_y_, start1_theta_, start_x_half_, start_y_min_, start_y_max_;
};

}  // namespace revreplay::sim
