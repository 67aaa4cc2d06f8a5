// The checks on a parameter set that need the simulator itself, made before a command writes
// anything (docs/cli.md "Meaning checked before anything is written"): the body accepts its
// parameters (each body checks its own: wheel track, physics step, sonar, arena size), the first
// trial's start pose is where the body can stand (it is not moved without a word), and every
// trial's goal square can be reached by the body. InputError naming the keys otherwise.
#pragma once

#include <string>

#include "body/body.hpp"
#include "model/params.hpp"
#include "model/task/kind.hpp"

namespace revreplay::sim {

void preflight(const model::Params& p);
// What preflight() depends on, as text: two parameter sets with the same key pass or fail it
// alike (a sweep checks each distinct body, start and goal once, not every condition).
std::string preflight_key(const model::Params& p);

// The same checks for another start pose and goal (an outside agent's, MazeEnv's reset options):
// whether the body stands at `q` when placed there (else `placed` is where it would be), and
// whether it can reach the goal square `g` (its point nearest the arena's centre, a hair inside).
bool can_stand(const model::Params& p, const body::Pose& q, body::Pose* placed = nullptr);
bool can_reach(const model::Params& p, const model::task::GoalRegion& g);

}  // namespace revreplay::sim
