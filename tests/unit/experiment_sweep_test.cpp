// Sweeps (experiment/sweep.hpp, through the command line): shards merge into the same files as
// one sweep, threads and an interrupted-then-resumed sweep give the same bytes, and bad sweep
// files exit 2 naming the line.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "test_support.hpp"

using namespace revreplay;
namespace fs = std::filesystem;

namespace {
void write_sweep(const std::string& path) {
  std::ofstream f(path);
  f << "[sweep]\nname = t\npresets = reference\nexperiments = 6\ntrials = 4\nseed = 3\n"
       "[set]\nbody.model = kinematic\nnumerics.integrator = euler\n"
       "[grid]\nreplay.enabled = true, false\nlearn.eta = 0.01, 1\n";
}
}  // namespace

TEST(Sweep, ShardsAndResumeGiveTheSameFilesAsOneRun) {
  test::TempDir tmp;
  const std::string cfg = tmp.str("s.ini");
  write_sweep(cfg);
  const std::string base = "sweep --config " + cfg + " --quiet";
  ASSERT_EQ(test::run_cli(base + " --threads 1 --out " + tmp.str("one")), 0);
  // Two shards as separate processes, then merged.
  const pid_t a = test::spawn(test::split(base + " --threads 1 --shard 1/2 --out " + tmp.str("sh1")));
  const pid_t b = test::spawn(test::split(base + " --threads 1 --shard 2/2 --out " + tmp.str("sh2")));
  ASSERT_EQ(test::wait_exit(a), 0);
  ASSERT_EQ(test::wait_exit(b), 0);
  ASSERT_EQ(test::run_cli("merge --config " + cfg + " --out " + tmp.str("merged") + " " + tmp.str("sh1") + " " + tmp.str("sh2")), 0);
  for (const char* f : {"trials_all.csv", "summary.csv"})
    EXPECT_EQ(test::slurp(tmp.str(std::string("merged/") + f)), test::slurp(tmp.str(std::string("one/") + f))) << f;
  // Threads and an interrupted-then-resumed run give the same bytes too.
  ASSERT_EQ(test::run_cli(base + " --threads 2 --out " + tmp.str("two")), 0);
  EXPECT_EQ(test::slurp(tmp.str("two/trials_all.csv")), test::slurp(tmp.str("one/trials_all.csv")));
  for (const auto& e : fs::directory_iterator(tmp.str("two")))
    if (e.is_directory()) fs::remove(e.path() / "parts" / "exp_00003.csv");
  ASSERT_EQ(test::run_cli(base + " --threads 2 --resume --out " + tmp.str("two")), 0);
  EXPECT_EQ(test::slurp(tmp.str("two/trials_all.csv")), test::slurp(tmp.str("one/trials_all.csv")));
  // Dry run lists the conditions.
  std::string err;
  EXPECT_EQ(test::run_cli(base + " --dry-run", &err), 0);
}

TEST(Sweep, BadSweepFilesExitTwoNamingTheLine) {
  test::TempDir tmp;
  struct Case {
    std::string text, message;
  };
  const std::vector<Case> cases = {
      {"[sweep]\nexperiments = ten\n", "s.ini:2"},
      {"[sweep]\ncolour = blue\n", "unknown key 'sweep.colour'"},
      {"[grid]\nlearn.tau_e = 0.1, -1\n", "s.ini:2"},
      {"[set]\nno.such = 1\n", "unknown key 'no.such'"},
      {"[condition.a]\nreplay.enabled = maybe\n", "s.ini:2"},
      {"[sweep]\npresets = nowhere\n", "--preset 'nowhere'"},
  };
  for (const Case& c : cases) {
    std::ofstream(tmp.str("s.ini")) << c.text;
    std::string err;
    EXPECT_EQ(test::run_cli("sweep --config " + tmp.str("s.ini") + " --out " + tmp.str("o"), &err), 2) << c.text;
    EXPECT_NE(err.find(c.message), std::string::npos) << err;
    EXPECT_FALSE(fs::exists(tmp.str("o")));
  }
  std::string err;
  EXPECT_EQ(test::run_cli("sweep --config " + tmp.str("s.ini") + " --shard 3/2 --out " + tmp.str("o"), &err), 2);
}
