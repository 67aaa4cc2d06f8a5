#include "common/threads.hpp"

#include <sched.h>

#include <algorithm>
#include <cstdlib>

#include "common/errors.hpp"
#include "common/number.hpp"

namespace revreplay {

ThreadCount default_threads() {
  ThreadCount t;
  cpu_set_t set;
  CPU_ZERO(&set);
  t.n = sched_getaffinity(0, sizeof set, &set) == 0 ? CPU_COUNT(&set) : 1;
  t.n = std::max(1, t.n);
  t.source = "affinity";
  if (const char* slurm = std::getenv("SLURM_CPUS_PER_TASK"); slurm && *slurm) {
    long long v = 0;
    if (!parse_integer(slurm, v) || v < 1 || v > kMaxThreads)
      throw InputError("SLURM_CPUS_PER_TASK='" + shown(slurm) + "' is not a whole number in [1, " + std::to_string(kMaxThreads) + "]");
    if (v < t.n) {
      t.n = int(v);
      t.source = "SLURM_CPUS_PER_TASK";
    }
  }
  return t;
}

}  // namespace revreplay
