// The checks on a parameter set that need the simulator itself, made before a command writes
// anything (docs/cli.md "Meaning checked before anything is written"): the body accepts its
// parameters (each body checks its own: wheel track, physics step, sonar, arena size), the first
// trial's start pose is where the body can stand (it is not moved without a word), and every
// trial's goal square can be reached by the body. InputError naming the keys otherwise.
#pragma once

#include <string>

#include "model/params.hpp"

namespace revreplay::sim {

void preflight(const model::Params& p);
// What preflight() depends on, as text: two parameter sets with the same key pass or fail it
// alike (a sweep checks each distinct body, start and goal once, not every condition).
std::string preflight_key(const model::Params& p);

}  // namespace revreplay::sim
