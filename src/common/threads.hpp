// The worker threads by default, for every front end (the CLI, the Python module): the CPUs this
// process may run on (sched_getaffinity, so `taskset` and cgroup CPU sets count), capped by
// SLURM_CPUS_PER_TASK when set. `source` says which decided ("affinity", "SLURM_CPUS_PER_TASK").
#pragma once

#include <string>

namespace revreplay {

// The most worker threads a run accepts (--threads, threads=, SLURM_CPUS_PER_TASK).
inline constexpr int kMaxThreads = 1024;

struct ThreadCount {
  int n = 1;
  std::string source;
};
// InputError if SLURM_CPUS_PER_TASK is set but not a whole number in [1, kMaxThreads].
ThreadCount default_threads();

}  // namespace revreplay
