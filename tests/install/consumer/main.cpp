// Uses revreplay::core as a library: resolves a preset, checks that the installed data files are
// there, and runs one closed-loop experiment, printing its trials as trials.csv rows.
#include <cstdio>
#include <filesystem>

#include "io/config.hpp"
#include "sim/closed_loop.hpp"
#include "version.hpp"

int main() {
  using namespace revreplay;
  if (!std::filesystem::exists(std::string(DATA_DIR) + "/models/reference.ini")) return 2;
  const model::Params p = io::resolve("reference", {"body.model=kinematic", "numerics.integrator=euler"}).params;
  sim::ExperimentSpec spec;
  spec.seed = 7;
  spec.trials = 3;
  const sim::ExperimentResult r = sim::run_experiment(p, spec);
  std::printf("revreplay %s: %zu trials\n", kVersion, r.trials.size());
  for (const auto& t : r.trials) std::printf("%d,%d,%.17g,%d,%d\n", t.experiment, t.trial, t.time_to_goal, t.timed_out ? 1 : 0, t.wall_hits);
  return r.trials.size() == 3 ? 0 : 1;
}
