// Faults and reproducibility: kill -9 at random moments then --resume gives the same bytes as an
// uninterrupted run; SIGINT keeps finished experiments; a manifest reruns to identical results.
// (The sweep's shards, resume and bad files: experiment_sweep_test.cpp.)
#include <gtest/gtest.h>
#include <fcntl.h>
#include <signal.h>
#include <spawn.h>
#include <sys/wait.h>

#include <chrono>
#include <fstream>
#include <thread>

#include "sim/rng.hpp"
#include "test_support.hpp"

using namespace revreplay;
namespace fs = std::filesystem;

namespace {

using test::slurp;
using test::spawn;
using test::split;
using test::wait_exit;

const std::string kRun = "run --experiments 40 --trials 6 --body kinematic --integrator euler --seed 5 --threads 2 --quiet";

}  // namespace

TEST(Faults, KillNineThenResumeGivesTheUninterruptedBytes) {
  test::TempDir tmp;
  ASSERT_EQ(test::run_cli(kRun + " --out " + tmp.str("ref")), 0);
  const std::string ref = slurp(tmp.str("ref/trials.csv"));
  sim::Rng rng(99);
  for (int round = 0; round < 4; ++round) {
    std::string dir = tmp.str("k");
    dir += std::to_string(round);
    auto args = split(kRun + " --out " + dir);
    const pid_t pid = spawn(args);
    std::this_thread::sleep_for(std::chrono::microseconds(long(rng.uniform(2e4, 2.5e5))));
    kill(pid, SIGKILL);
    wait_exit(pid);
    args.push_back("--resume");
    ASSERT_EQ(wait_exit(spawn(args)), 0);
    EXPECT_EQ(slurp(dir + "/trials.csv"), ref) << "round " << round;
  }
}

TEST(Faults, SigintKeepsFinishedExperimentsAndResumes) {
  test::TempDir tmp;
  ASSERT_EQ(test::run_cli(kRun + " --out " + tmp.str("ref")), 0);
  auto args = split(kRun + " --out " + tmp.str("i"));
  const pid_t pid = spawn(args);
  // Interrupt once the run is under way (its first experiment is on disk), however slow the build.
  for (int k = 0; k < 2000 && !(fs::exists(tmp.str("i/parts")) && !fs::is_empty(tmp.str("i/parts"))); ++k)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  kill(pid, SIGINT);
  const int rc = wait_exit(pid);
  EXPECT_TRUE(rc == 130 || rc == 0) << rc;  // 0 if it had already finished
  // What is on disk is complete: whole experiments only, each with all its trials.
  const std::string part = slurp(tmp.str("i/trials.csv"));
  const long lines = std::count(part.begin(), part.end(), '\n');
  EXPECT_EQ((lines - 1) % 6, 0) << part;
  args.push_back("--resume");
  ASSERT_EQ(wait_exit(spawn(args)), 0);
  EXPECT_EQ(slurp(tmp.str("i/trials.csv")), slurp(tmp.str("ref/trials.csv")));
}

TEST(Reproducibility, ManifestRerunsToIdenticalBytes) {
  test::TempDir tmp;
  ASSERT_EQ(test::run_cli("run --experiments 3 --trials 3 --body kinematic --integrator euler --seed 8 --quiet --tau-e 0.2 "
                          "--set learn.eta=0.1 --out " + tmp.str("a")), 0);
  ASSERT_EQ(test::run_cli("rerun --manifest " + tmp.str("a/manifest.json") + " --out " + tmp.str("b")), 0);
  EXPECT_EQ(slurp(tmp.str("a/trials.csv")), slurp(tmp.str("b/trials.csv")));
  const std::string traj = test::source("validation/trajectories/straight_goal.csv");
  ASSERT_EQ(test::run_cli("trace --trajectory " + traj + " --integrator cvode --out " + tmp.str("c")), 0);
  ASSERT_EQ(test::run_cli("rerun --manifest " + tmp.str("c/manifest.json") + " --out " + tmp.str("d")), 0);
  for (const char* f : {"rates.csv", "action.csv", "weights_final.csv", "events.csv"})
    EXPECT_EQ(slurp(tmp.str(std::string("c/") + f)), slurp(tmp.str(std::string("d/") + f))) << f;
}

TEST(Faults, ANumericalFailureIsRecordedAndTheOthersCarryOn) {
  test::TempDir tmp;
  // CVODE allowed 3 steps per output: every experiment fails with CV_TOO_MUCH_WORK.
  std::string err;
  EXPECT_EQ(test::run_cli("run --experiments 2 --trials 1 --body kinematic --integrator cvode --set numerics.max_steps=3 "
                          "--quiet --out " + tmp.str("f"), &err),
            3)
      << err;
  const std::string f = slurp(tmp.str("f/failures.csv"));
  EXPECT_NE(f.find("CV_TOO_MUCH_WORK"), std::string::npos) << f;
  EXPECT_NE(f.find("largest weighted local errors"), std::string::npos) << f;
  EXPECT_EQ(std::count(f.begin(), f.end(), '\n'), 3);  // header + 2 experiments
  EXPECT_TRUE(fs::exists(tmp.str("f/trials.csv")));
  EXPECT_NE(slurp(tmp.str("f/manifest.json")).find("\"failed\": 2"), std::string::npos);
}
