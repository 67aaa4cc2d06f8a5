// The default worker count follows the CPUs the process may use (sched_getaffinity: taskset,
// cgroup CPU sets) and SLURM_CPUS_PER_TASK, and the manifest says which decided.
#include <gtest/gtest.h>
#include <sched.h>

#include "test_support.hpp"

using namespace revreplay;

namespace {
// Runs `run` with an environment/launcher prefix; the exit code, and the manifest in *m.
int run_with(const std::string& prefix, const test::TempDir& tmp, const std::string& name, std::string* m,
             const std::string& extra = "") {
  const std::string out = tmp.str(name);
  const int rc = std::system((prefix + " " + test::binary() + " run --experiments 3 --trials 1 --body kinematic " +
                              "--integrator euler --quiet " + extra + " --out " + out + " 2>/dev/null").c_str());
  *m = test::slurp(out + "/manifest.json");
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}
}  // namespace

TEST(Threads, DefaultFollowsTheCpuSetAndSlurm) {
  test::TempDir tmp;
  cpu_set_t set;
  CPU_ZERO(&set);
  ASSERT_EQ(sched_getaffinity(0, sizeof set, &set), 0);
  const std::string cpus = std::to_string(CPU_COUNT(&set));
  std::string m;
  ASSERT_EQ(run_with("env -u SLURM_CPUS_PER_TASK", tmp, "all", &m), 0);
  EXPECT_NE(m.find("\"threads\": " + cpus + ","), std::string::npos) << m;
  EXPECT_NE(m.find("\"threads_from\": \"affinity\""), std::string::npos);
  // One CPU allowed (taskset): one worker.
  ASSERT_EQ(run_with("env -u SLURM_CPUS_PER_TASK taskset -c 0", tmp, "one", &m), 0);
  EXPECT_NE(m.find("\"threads\": 1,"), std::string::npos) << m;
  // SLURM's allocation caps it; a larger one does not raise it above the CPU set.
  ASSERT_EQ(run_with("SLURM_CPUS_PER_TASK=1", tmp, "slurm1", &m), 0);
  EXPECT_NE(m.find("\"threads\": 1,"), std::string::npos) << m;
  EXPECT_NE(m.find("\"threads_from\": \"SLURM_CPUS_PER_TASK\""), std::string::npos) << m;
  ASSERT_EQ(run_with("SLURM_CPUS_PER_TASK=64", tmp, "slurm64", &m), 0);
  EXPECT_NE(m.find("\"threads\": " + cpus + ","), std::string::npos) << m;
  // --threads wins; a nonsense SLURM value is refused by name.
  ASSERT_EQ(run_with("SLURM_CPUS_PER_TASK=1", tmp, "explicit", &m, "--threads 2"), 0);
  EXPECT_NE(m.find("\"threads_from\": \"--threads\""), std::string::npos) << m;
  std::string err;
  setenv("SLURM_CPUS_PER_TASK", "two", 1);
  EXPECT_EQ(test::run_cli("run --experiments 1 --trials 1 --out " + tmp.str("bad"), &err), 2);
  unsetenv("SLURM_CPUS_PER_TASK");
  EXPECT_NE(err.find("SLURM_CPUS_PER_TASK='two'"), std::string::npos) << err;
}
