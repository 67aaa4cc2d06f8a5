// Tasks (parameter task.kind): where the goal of each trial is. sim::Task (sim/task.hpp) builds
// the rest of the task (arena, start poses, timeout, the goal test and witness) around the kind
// chosen here, and both closed loops and the event location ask sim::Task, never the parameters.
//
// Registered kinds (registry.cpp, docs/model.md "Tasks beyond the paper's"):
//   water_maze  the paper's: a hidden square goal at (goal.x, goal.y) in every trial
//   reversal    the same until trial goal.move_after_trial, then at (goal.moved_x, goal.moved_y)
// A new task is one file here defining `const Kind& <name>_task()` and one line in registry.cpp's
// list.
#pragma once

#include <string>
#include <vector>

#include "model/params.hpp"

namespace revreplay::model::task {

struct GoalRegion {
  double x = 0, y = 0, half_width = 0;  // a square: centre and half width (m)
};

class Kind {
 public:
  virtual ~Kind() = default;
  // One line for the parameter's documentation.
  virtual std::string summary() const = 0;
  // The goal of trial n (1-based).
  virtual GoalRegion goal(const Params& p, int trial) const = 0;
  // Refuses parameter values the task cannot use (InputError naming the keys).
  virtual void validate(const Params&) const {}
};

// The registered kinds' names, in the order of the task.kind choice (the first is the default).
const std::vector<std::string>& names();
// The kind p.task_kind selects.
const Kind& kind(const Params& p);
// task.kind's documentation: every kind with its summary.
std::string documentation();

}  // namespace revreplay::model::task
