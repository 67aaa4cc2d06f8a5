// Sweeps: a config names presets, a grid of parameter values (or explicit conditions) and the
// experiment counts; every (condition, experiment) pair is one work item with its own random
// streams (seed, condition, experiment), so the numbers do not depend on threads, shards or
// resume pattern. Results are written per item, atomically; --resume skips finished items;
// --shard K/N runs the K-th of N disjoint slices; merge combines shard directories.
//
// Sweep file (.ini):
//   [sweep]
//   name = fig5_grid           # optional label
//   presets = reference, paper # one or more
//   experiments = 40
//   trials = 20
//   seed = 1
//   paired = true              # experiment k of every condition shares its initial weights and
//                              # start poses (common random numbers for the paired tests)
//   [set]                      # overrides applied to every condition
//   body.model = kinematic
//   [grid]                     # the cartesian product of these values
//   replay.enabled = true, false
//   learn.tau_e = 0.04, 0.2, 1, 5
//   [condition.replay_best]    # or explicit conditions (instead of, or added to, the grid)
//   replay.enabled = true
//   learn.tau_e = 0.04
#pragma once

#include <atomic>
#include <map>
#include <string>
#include <utility>
#include <vector>

#include "experiment/provenance.hpp"
#include "io/manifest.hpp"
#include "model/params.hpp"

namespace revreplay::experiment {

struct Condition {
  std::string name;     // directory name, e.g. "reference__replay.enabled=true__learn.tau_e=0.04"
  std::string preset;
  std::vector<std::pair<std::string, std::string>> settings;  // preset -> [set] -> these
  model::Params params;
};

struct SweepConfig {
  std::string name, path;
  int experiments = 40;
  int trials = 20;
  std::uint64_t seed = 1;
  bool paired = true;
  std::vector<Condition> conditions;
};

// Reads and validates a sweep file (InputError naming file, line and key); `overrides`
// ("key=value", from --set) apply to every condition after the file's [set].
SweepConfig read_sweep(const std::string& path, const std::vector<std::string>& overrides = {});
// The same from text in memory (`name` stands for the file in messages).
SweepConfig parse_sweep(const std::string& text, const std::string& name, const std::vector<std::string>& overrides = {});

struct Shard {
  int k = 1, n = 1;  // the k-th of n (1-based)
};
Shard parse_shard(const std::string& text);

struct SweepOutcome {
  int items = 0, done = 0, resumed = 0, failed = 0;
  bool interrupted = false;
  double wall_seconds = 0, simulated_seconds = 0;
};

SweepOutcome run_sweep(const SweepConfig& cfg, const std::string& out, int threads, const Shard& shard, bool resume,
                       bool quiet, const std::atomic<bool>& stop);

// The provenance of every condition's experiments (experiment/provenance.hpp).
std::map<std::string, Provenance> sweep_provenance(const SweepConfig& cfg);

// Assembles DIR/<condition>/trials.csv, DIR/trials_all.csv and DIR/summary.csv from the parts
// present, into `files` (renamed into place by its commit()); returns the number of (condition,
// experiment) items complete.
int assemble(const SweepConfig& cfg, const std::string& out, io::PendingFiles& files);

// A merge, checked: every shard (a sweep directory of this configuration, not in use) and every
// part in it read, before anything is written; the files to copy (identical items may repeat in
// two shards, different ones are an error). InputError on any mismatch, corrupt part or a file
// that is not a regular file. Writes nothing.
struct MergePlan {
  std::vector<std::pair<std::string, std::string>> copies;  // source path, destination relative to the output
};
MergePlan plan_merge(const SweepConfig& cfg, const std::vector<std::string>& shards);
// Copies the plan's files into `out` (a staging directory: io/output_dir.hpp), writes its
// provenance and assembles into `files`; Interrupted if `stop` is set; returns assemble()'s count.
int apply_merge(const SweepConfig& cfg, const MergePlan& plan, const std::string& out, io::PendingFiles& files,
                const std::atomic<bool>& stop);

}  // namespace revreplay::experiment
