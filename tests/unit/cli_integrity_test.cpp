// Integrity of results between runs (issue 10): one test per class of failure, each on inputs it
// builds itself, asserting the exit code, the message, and that the output directory is
// unchanged (its file list and bytes before and after).
//   provenance   --resume / merge refuse parts of another configuration, naming the first key
//   ownership    a non-empty --out is refused unless --force; a locked directory is refused
//   interruption a signal in exploration, a wall manoeuvre, a reward period or between trials
//                exits 130 with "interrupted": true and nothing --resume would trust
//   no NaN       a non-finite state stops trace with exit 3 and no output
//   inputs       empty / section-less / directory / device inputs, grid and --set conflicts,
//                out-of-range study lists, an oversize trace
//   readable     a corrupt part names file:line:column; BOM, tab and long values are shown
//   rerun        changed inputs and self-calling manifests are refused
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/file.h>

#include <chrono>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <thread>

#include "test_support.hpp"

using namespace revreplay;
namespace fs = std::filesystem;
using test::slurp;
using test::tree;

namespace {

const std::string kFast = " --body kinematic --integrator euler --quiet";

using test::expect_refused;

// Sets REVREPLAY_TEST_SIGNAL_AT for the scope: the binary raises SIGINT at that event.
struct SignalAt {
  explicit SignalAt(const std::string& at) { setenv("REVREPLAY_TEST_SIGNAL_AT", at.c_str(), 1); }
  ~SignalAt() { unsetenv("REVREPLAY_TEST_SIGNAL_AT"); }
};

std::vector<std::vector<std::string>> csv_rows(const std::string& path) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream is(slurp(path));
  std::string line;
  std::getline(is, line);  // header
  while (std::getline(is, line)) rows.push_back(test::split([&] {
    std::string s = line;
    for (char& c : s)
      if (c == ',') c = ' ';
    return s;
  }()));
  return rows;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Provenance.

TEST(Provenance, ResumeWithAnotherConfigurationIsRefusedNamingTheKey) {
  test::TempDir tmp;
  const std::string out = tmp.str("r");
  const std::string common = "run --experiments 3 --quiet --out " + out;
  const std::string base = common + " --trials 2 --seed 4 --body kinematic --integrator euler";
  ASSERT_EQ(test::run_cli(base), 0);
  fs::remove(out + "/parts/exp_00002.csv");  // an unfinished experiment, as after a kill
  const std::string rest = " --body kinematic --integrator euler --resume";
  expect_refused(common + " --trials 2 --seed 5" + rest, 2, "run.seed = 4 there, 5 now", out);
  expect_refused(base + " --resume --tau-e 0.25", 2, "learn.tau_e = 1 there, 0.25 now", out);
  expect_refused(common + " --trials 3 --seed 4" + rest, 2, "run.trials = 2 there, 3 now", out);
  expect_refused(base + " --resume --preset paper", 2, "there,", out);
  expect_refused(common + " --trials 2 --seed 4 --body ode --integrator euler --resume", 2, "body.model = kinematic there, ode now",
                 out);
  expect_refused(common + " --trials 2 --seed 4 --body kinematic --integrator cvode --resume", 2,
                 "numerics.integrator = euler there, cvode now", out);
  // An option given twice with the --set spelling is refused, not resolved by order.
  expect_refused(base + " --resume --set numerics.integrator=cvode", 2,
                 "--set 'numerics.integrator=cvode' and --integrator 'euler' both set 'numerics.integrator'", out);
  // A part whose digest line was edited is refused by name, too.
  std::string part = slurp(out + "/parts/exp_00001.csv");
  part.replace(part.find('=') + 1, 4, "0000");
  test::write_file(out + "/parts/exp_00001.csv", part);
  expect_refused(base + " --resume", 2, "exp_00001.csv: made by another configuration", out);
}

TEST(Provenance, SweepResumeAndMergeRefuseOtherSweeps) {
  test::TempDir tmp;
  const std::string cfg = tmp.str("s.ini");
  test::write_file(cfg, "[sweep]\nexperiments = 2\ntrials = 2\nseed = 3\n[set]\nbody.model = kinematic\nnumerics.integrator = euler\n"
             "[grid]\nreplay.enabled = true, false\n");
  const std::string base = "sweep --quiet --config " + cfg;
  ASSERT_EQ(test::run_cli(base + " --out " + tmp.str("a")), 0);
  expect_refused(base + " --resume --set learn.eta=0.5 --out " + tmp.str("a"), 2, "learn.eta = 0.01 there, 0.5 now",
                 tmp.str("a"));
  // --resume into a new directory starts from nothing (a requeued array task does this).
  EXPECT_EQ(test::run_cli(base + " --resume --out " + tmp.str("new")), 0);
  EXPECT_EQ(slurp(tmp.str("new/trials_all.csv")), slurp(tmp.str("a/trials_all.csv")));
  // An edited grid: another set of conditions in the same directory.
  test::write_file(tmp.str("s2.ini"), "[sweep]\nexperiments = 2\ntrials = 2\nseed = 3\n[set]\nbody.model = kinematic\n"
                           "numerics.integrator = euler\n[grid]\nreplay.enabled = true\n");
  expect_refused("sweep --quiet --config " + tmp.str("s2.ini") + " --resume --out " + tmp.str("a"), 2,
                 "holds condition 'reference__replay.enabled=false', which this sweep does not have", tmp.str("a"));
  // Shards of two different sweeps (another --set) do not merge; nothing is written.
  ASSERT_EQ(test::run_cli(base + " --shard 1/2 --out " + tmp.str("s1")), 0);
  ASSERT_EQ(test::run_cli(base + " --shard 2/2 --set learn.eta=0.5 --out " + tmp.str("s2")), 0);
  const std::string merge = "merge --config " + cfg + " --out " + tmp.str("m") + " ";
  expect_refused(merge + tmp.str("s1") + " " + tmp.str("s2"), 2, "learn.eta", tmp.str("m"));
  EXPECT_FALSE(fs::exists(tmp.str("m")));
  // A missing shard, or one that is not a shard at all, is found before anything is copied.
  expect_refused(merge + tmp.str("s1") + " " + tmp.str("nowhere"), 2, "does not exist", tmp.str("m"));
  fs::create_directories(tmp.str("empty"));
  expect_refused(merge + tmp.str("s1") + " " + tmp.str("empty"), 2, "no provenance.json", tmp.str("m"));
  EXPECT_FALSE(fs::exists(tmp.str("m")));
  // The right shards merge.
  ASSERT_EQ(test::run_cli(base + " --shard 2/2 --out " + tmp.str("s3")), 0);
  EXPECT_EQ(test::run_cli(merge + tmp.str("s1") + " " + tmp.str("s3")), 0);
  EXPECT_EQ(slurp(tmp.str("m/trials_all.csv")), slurp(tmp.str("a/trials_all.csv")));
}

// ---------------------------------------------------------------------------------------------
// Ownership of output directories.

TEST(Ownership, ANonEmptyOutIsRefusedUnlessForced) {
  test::TempDir tmp;
  const std::string out = tmp.str("o");
  fs::create_directories(out);
  test::write_file(out + "/notes.txt", "mine\n");
  const std::string traj = test::source("validation/trajectories/straight_goal.csv");
  for (const std::string& cmd : std::vector<std::string>{"run --experiments 1 --trials 1" + kFast, "trace --trajectory " + traj,
                                 "replay-analysis --runs 0 --tau-es 1 --psi-maxes 4 --lengths 0.5"})
    expect_refused(cmd + " --out " + out, 2, "is not empty", out);
  // --force does not replace a directory revreplay did not write (issue 21: it used to delete
  // notes.txt), and replaces one it did.
  expect_refused("run --experiments 1 --trials 1" + kFast + " --force --out " + out, 2, "is not a revreplay output", out);
  EXPECT_EQ(slurp(out + "/notes.txt"), "mine\n");
  fs::remove(out + "/notes.txt");
  ASSERT_EQ(test::run_cli("run --experiments 2 --trials 1" + kFast + " --out " + out), 0);
  ASSERT_EQ(test::run_cli("run --experiments 1 --trials 1" + kFast + " --force --out " + out), 0);
  EXPECT_FALSE(fs::exists(out + "/parts/exp_00001.csv"));  // the replaced run's files are gone
  EXPECT_TRUE(fs::exists(out + "/trials.csv"));
  EXPECT_FALSE(fs::exists(out + "/.revreplay.lock"));  // the lock goes with the process
  // A run again into it: refused, and nothing of the first run is touched.
  expect_refused("run --experiments 2 --trials 1" + kFast + " --out " + out, 2, "give --resume", out);
  expect_refused("run --experiments 1 --trials 1" + kFast + " --resume --force --out " + out, 2, "exclude each other", out);
}

TEST(Ownership, ALockedDirectoryIsRefusedAndTheLockIsReleasedOnEveryExit) {
  test::TempDir tmp;
  const std::string out = tmp.str("o");
  fs::create_directories(out);
  {
    // Another process (this test) holds the lock.
    const int fd = ::open((out + "/.revreplay.lock").c_str(), O_RDWR | O_CREAT, 0644);
    ASSERT_GE(fd, 0);
    ASSERT_EQ(::flock(fd, LOCK_EX | LOCK_NB), 0);
    ASSERT_EQ(::write(fd, "pid 42\n", 7), 7);
    expect_refused("run --experiments 1 --trials 1" + kFast + " --out " + out, 2, "in use by another revreplay process (pid 42)",
                   out);
    expect_refused("run --experiments 1 --trials 1" + kFast + " --resume --out " + out, 2, "in use", out);
    expect_refused("run --experiments 1 --trials 1" + kFast + " --force --out " + out, 2, "in use", out);
    ::close(fd);
  }
  fs::remove(out + "/.revreplay.lock");
  // Released after success, an input error, a numerical failure and an interrupt.
  EXPECT_EQ(test::run_cli("run --experiments 1 --trials 1" + kFast + " --out " + tmp.str("ok")), 0);
  EXPECT_EQ(test::run_cli("run --experiments 1 --trials 1 --body kinematic --integrator cvode --quiet "
                          "--set numerics.max_steps=3 --out " + tmp.str("num")),
            3);
  {
    const SignalAt at("trial_start:1");
    EXPECT_EQ(test::run_cli("run --experiments 1 --trials 1" + kFast + " --out " + tmp.str("int")), 130);
  }
  for (const char* d : {"ok", "num", "int"}) EXPECT_FALSE(fs::exists(tmp.str(d) + "/.revreplay.lock")) << d;
  EXPECT_EQ(test::run_cli("run --experiments 1 --trials 1" + kFast + " --resume --out " + tmp.str("int")), 0);
  // Two processes started at once on one directory: one runs, the other is refused.
  const std::string two = "run --experiments 8 --trials 3 --seed 2" + kFast + " --threads 1 --out " + tmp.str("two");
  const pid_t a = test::spawn(test::split(two));
  const pid_t b = test::spawn(test::split(two));
  const int ra = test::wait_exit(a), rb = test::wait_exit(b);
  EXPECT_EQ(std::min(ra, rb), 0);
  EXPECT_EQ(std::max(ra, rb), 2);
  ASSERT_EQ(test::run_cli(two.substr(0, two.find(" --out")) + " --out " + tmp.str("ref")), 0);
  EXPECT_EQ(slurp(tmp.str("two/trials.csv")), slurp(tmp.str("ref/trials.csv")));
}

// ---------------------------------------------------------------------------------------------
// Interruption at a chosen phase. REVREPLAY_TEST_SIGNAL_AT makes the binary raise SIGINT when
// the experiment reaches that event of that trial (src/experiment/runner.cpp).

struct Engine {
  const char* name;
  const char* args;
};

class Interrupt : public ::testing::TestWithParam<Engine> {};

TEST_P(Interrupt, AtEveryPhaseExits130AndLeavesNothingResumeWouldTrust) {
  test::TempDir tmp;
  const std::string base = std::string("run --experiments 1 --trials 4 --quiet --record-trajectory --record-weights ") +
                           GetParam().args + " --set trial.timeout=40";
  ASSERT_EQ(test::run_cli(base + " --out " + tmp.str("ref")), 0);
  // The phases this experiment goes through: a wall, a reward, and the last trial's reward.
  int wall_trial = 0, goal_trial = 0;
  const auto rows = csv_rows(tmp.str("ref/trials.csv"));
  ASSERT_EQ(rows.size(), 4u);
  for (const auto& r : rows) {
    if (!wall_trial && std::stoi(r[4]) > 0) wall_trial = std::stoi(r[1]);
    if (!goal_trial && r[3] == "0") goal_trial = std::stoi(r[1]);
  }
  ASSERT_GT(wall_trial, 0) << "the reference experiment hits no wall";
  ASSERT_GT(goal_trial, 0) << "the reference experiment reaches no goal";
  ASSERT_EQ(rows.back()[3], "0") << "the last trial must end at the goal";
  const std::vector<std::string> phases = {"explore:2", "wall:" + std::to_string(wall_trial), "goal:" + std::to_string(goal_trial),
                                           "trial_start:3", "goal:4"};
  for (const std::string& phase : phases) {
    const std::string dir = tmp.str("i_" + phase.substr(0, phase.find(':')) + phase.substr(phase.find(':') + 1));
    {
      const SignalAt at(phase);
      std::string err;
      EXPECT_EQ(test::run_cli(base + " --out " + dir, &err), 130) << phase << "\n" << err;
      EXPECT_NE(err.find("interrupted"), std::string::npos) << err;
    }
    EXPECT_NE(slurp(dir + "/manifest.json").find("\"interrupted\": true"), std::string::npos) << phase;
    EXPECT_FALSE(fs::exists(dir + "/parts/exp_00000.csv")) << phase << ": a part of an unfinished experiment";
    EXPECT_FALSE(fs::exists(dir + "/.revreplay.lock")) << phase;
    // --resume redoes the experiment and gives the uninterrupted bytes.
    ASSERT_EQ(test::run_cli(base + " --resume --out " + dir), 0) << phase;
    for (const char* f : {"trials.csv", "trajectories/exp_00000.csv", "trajectories/exp_00000_events.csv",
                          "weights/exp_00000_trial_04.csv"})
      EXPECT_EQ(slurp(dir + "/" + f), slurp(tmp.str("ref/") + f)) << phase << ": " << f;
  }
}

INSTANTIATE_TEST_SUITE_P(Engines, Interrupt,
                         ::testing::Values(Engine{"published", "--body kinematic --integrator euler --seed 2"},
                                           Engine{"ode_cvode", "--body ode --integrator cvode --seed 1"}),
                         [](const auto& p) { return std::string(p.param.name); });

TEST(Interrupt, ASignalDuringATraceLeavesNoFiles) {
  test::TempDir tmp;
  // A long trajectory and tight tolerances: seconds of work, during which the recordings are
  // streamed to *.tmp files.
  std::string traj = "t,x,y,theta,reward\n";
  for (int k = 0; k <= 60000; ++k) {
    const double t = 0.01 * k;
    traj += std::to_string(t) + "," + std::to_string(0.6 * std::cos(0.05 * t)) + "," + std::to_string(0.6 * std::sin(0.05 * t)) +
            "," + std::to_string(0.05 * t + 1.5708) + ",0\n";
  }
  test::write_file(tmp.str("long.csv"), traj);
  for (int sig : {SIGINT, SIGTERM}) {
    const std::string out = tmp.str("t" + std::to_string(sig));
    const pid_t pid = test::spawn(test::split("trace --trajectory " + tmp.str("long.csv") + " --rtol 1e-10 --atol 1e-12 --out " + out));
    // Signal once the recordings are being written (polled, not a guessed sleep).
    bool writing = false;
    for (int k = 0; k < 20000 && !writing; ++k) {
      std::error_code ec;
      const std::string staged = out + "/.revreplay-staging/rates.csv.tmp";  // (io/output_dir.hpp)
      if (fs::exists(staged, ec) && fs::file_size(staged, ec) > 0) writing = true;
      else std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    ASSERT_TRUE(writing);
    kill(pid, sig);
    EXPECT_EQ(test::wait_exit(pid), 128 + sig);
    EXPECT_FALSE(fs::exists(out)) << "an interrupted trace left " << tree(out).size() << " files";
  }
}

// ---------------------------------------------------------------------------------------------
// No NaN is ever written.

TEST(NoNaN, ANonFiniteStateStopsTheTraceWithExitThreeAndNoOutput) {
  test::TempDir tmp;
  const std::string traj = test::source("validation/trajectories/winding_two_goals.csv");
  std::string err;
  // The published stepper at 20x its step overflows.
  expect_refused("trace --trajectory " + traj + " --integrator euler --dt 0.2 --out " + tmp.str("n"), 3, "non-finite value at t = ",
                 tmp.str("n"));
  EXPECT_FALSE(fs::exists(tmp.str("n")));
  // Into an existing empty directory: still nothing (not even a lock file) is left in it.
  fs::create_directories(tmp.str("e"));
  expect_refused("trace --trajectory " + traj + " --integrator euler --dt 0.2 --out " + tmp.str("e"), 3, "(nothing was written)",
                 tmp.str("e"));
  EXPECT_TRUE(fs::is_empty(tmp.str("e")));
  // The message names the block and cell.
  test::run_cli("trace --trajectory " + traj + " --integrator euler --dt 0.2 --out " + tmp.str("n"), &err);
  EXPECT_TRUE(err.find(": D_") != std::string::npos || err.find(": I_") != std::string::npos ||
              err.find(": F_") != std::string::npos || err.find(": psi_") != std::string::npos)
      << err;
}

// ---------------------------------------------------------------------------------------------
// Inputs mean what they say.

struct BadInput {
  const char* name;
  std::string file;  // written to DIR/in.ini unless empty
  std::string args;  // DIR is replaced by the test's directory
  std::string message;
};

class Inputs : public ::testing::TestWithParam<BadInput> {};

TEST_P(Inputs, ExitTwoWithAPreciseMessageAndWriteNothing) {
  test::TempDir tmp;
  const BadInput& c = GetParam();
  if (!c.file.empty()) test::write_file(tmp.str("in.ini"), c.file);
  fs::create_directories(tmp.str("adir"));
  std::string args = c.args;
  for (std::size_t p; (p = args.find("DIR")) != std::string::npos;) args.replace(p, 3, tmp.str());
  for (std::size_t p; (p = args.find("SRC")) != std::string::npos;) args.replace(p, 3, test::source(""));
  expect_refused(args + " --out " + tmp.str("o"), 2, c.message, tmp.str());
  EXPECT_FALSE(fs::exists(tmp.str("o")));
}

const std::string kSweepHead = "[sweep]\nexperiments = 2\ntrials = 2\n";

INSTANTIATE_TEST_SUITE_P(
    Cases, Inputs,
    ::testing::Values(
        BadInput{"empty_sweep", " ", "sweep --config DIR/in.ini", "no [sweep] section"},
        BadInput{"comment_only_sweep", "# nothing\n", "sweep --config DIR/in.ini", "no [sweep] section"},
        BadInput{"sectionless_sweep", "[set]\nlearn.eta = 0.1\n", "sweep --config DIR/in.ini", "no [sweep] section"},
        BadInput{"sweep_without_trials", "[sweep]\nexperiments = 2\n", "sweep --config DIR/in.ini", "both experiments and trials"},
        BadInput{"sweep_is_directory", "", "sweep --config DIR/adir", "is a directory, not a file"},
        BadInput{"sweep_is_device", "", "sweep --config /dev/null", "not a regular file"},
        BadInput{"set_and_grid", kSweepHead + "[set]\nlearn.eta = 0.1\n[grid]\nlearn.eta = 0.1, 1\n", "sweep --config DIR/in.ini",
                 "in.ini:5: key 'learn.eta' is set in [set] and in [grid] (line 7)"},
        BadInput{"cli_set_on_grid_key", kSweepHead + "[grid]\nlearn.eta = 0.1, 1\n", "sweep --config DIR/in.ini --set learn.eta=3",
                 "sweeps 'learn.eta' in [grid]"},
        BadInput{"cli_set_on_condition_key", kSweepHead + "[condition.a]\nlearn.eta = 0.1\n",
                 "sweep --config DIR/in.ini --set learn.eta=3", "in [condition.a]"},
        BadInput{"duplicated_key", kSweepHead + "[set]\nlearn.eta = 0.1\nlearn.eta = 0.2\n", "sweep --config DIR/in.ini",
                 "in.ini:6: key 'set.learn.eta' repeats line 5"},
        BadInput{"preset_is_directory", "", "run --experiments 1 --trials 1 --preset DIR/adir", "is a directory, not a file"},
        BadInput{"preset_is_device", "", "run --experiments 1 --trials 1 --preset /dev/zero", "not a regular file"},
        BadInput{"config_is_directory", "", "run --experiments 1 --trials 1 --config DIR/adir", "is a directory, not a file"},
        BadInput{"trajectory_is_directory", "", "trace --trajectory DIR/adir", "is a directory, not a file"},
        BadInput{"trajectory_is_device", "", "trace --trajectory /dev/zero", "not a regular file"},
        BadInput{"weights_is_directory", "",
                 "trace --trajectory SRC/validation/trajectories/straight_goal.csv --weights DIR/adir", "is a directory"},
        BadInput{"negative_tau_e", "", "replay-analysis --tau-es 1,-1", "--tau-es value -1"},
        BadInput{"nan_psi_max", "", "replay-analysis --psi-maxes 4,nan", "--psi-maxes value 'nan' is not a finite number"},
        BadInput{"psi_max_below_ss", "", "replay-analysis --psi-maxes 0.01", "--psi-maxes"},
        BadInput{"duplicate_tau_e", "", "replay-analysis --tau-es 0.5,1,0.5", "--tau-es lists 0.5 twice"},
        BadInput{"negative_runs", "", "replay-analysis --runs -1", "--runs -1 must be in [0, 1000]"},
        BadInput{"huge_length", "", "replay-analysis --lengths 0.5,40", "--lengths value 40 must be in"},
        BadInput{"empty_list_entry", "", "replay-analysis --lengths 0.5,,0.7", "--lengths value '' is not a finite number"},
        BadInput{"oversize_trace", "", "trace --trajectory SRC/validation/trajectories/straight_goal.csv --max-output-gb 0.000001",
                 "raise --sample-dt"},
        BadInput{"bad_size_limit", "", "trace --trajectory SRC/validation/trajectories/straight_goal.csv --max-output-gb -1",
                 "--max-output-gb"}),
    [](const auto& p) { return std::string(p.param.name); });

TEST(Inputs, AGapInTheTrajectoryIsSizedBeforeAnythingIsWritten) {
  test::TempDir tmp;
  // 2 x 10^6 samples of ~16 kB at the default 10 ms: ~30 GB, over the 4 GB default.
  test::write_file(tmp.str("gap.csv"), "t,x,y,theta,reward\n0,0,0,0,0\n20000,0.1,0,0,0\n");
  expect_refused("trace --trajectory " + tmp.str("gap.csv") + " --out " + tmp.str("o"), 2, "raise --sample-dt to at least",
                 tmp.str());
  // As the message says: a coarser sampling fits.
  EXPECT_EQ(test::run_cli("trace --trajectory " + tmp.str("gap.csv") + " --sample-dt 100 --out " + tmp.str("o")), 0);
}

// ---------------------------------------------------------------------------------------------
// Readable failures.

TEST(Readable, ACorruptPartNamesFileLineAndColumn) {
  test::TempDir tmp;
  const std::string out = tmp.str("r");
  const std::string base = "run --experiments 2 --trials 3 --seed 4" + kFast + " --out " + out;
  ASSERT_EQ(test::run_cli(base), 0);
  const std::string part = out + "/parts/exp_00001.csv";
  const std::string good = slurp(part);
  // Lines: 1 provenance, 2 header, 3.. trials.
  auto line_start = [&](const std::string& s, int line) {
    std::size_t p = 0;
    for (int k = 1; k < line; ++k) p = s.find('\n', p) + 1;
    return p;
  };
  struct Case {
    std::string name, text, message;
  };
  std::string bad_number = good, nan_field = good, dup = good, trunc = good, extra = good, header = good;
  {
    const std::size_t p = line_start(good, 4);
    const std::size_t c2 = good.find(',', good.find(',', p) + 1);  // after field 2
    bad_number.replace(c2 + 1, good.find(',', c2 + 1) - c2 - 1, "12.5x");
    nan_field.replace(c2 + 1, good.find(',', c2 + 1) - c2 - 1, "nan");
    const std::size_t p5 = line_start(good, 5);
    dup = good.substr(0, p5) + good.substr(line_start(good, 4), p5 - line_start(good, 4)) + good.substr(p5);
    trunc = good.substr(0, p5);
    extra.insert(line_start(good, 3), "1,1,2,0,0,0,0,0,0,0,0,0,0,7\n");  // one field more than the 13 columns
    header.replace(line_start(good, 2), 1, "E");
  }
  const std::vector<Case> cases = {
      {"bad number", bad_number, "exp_00001.csv:4:3 (time_to_goal_s): value '12.5x' is not a finite number"},
      {"NaN field", nan_field, "exp_00001.csv:4:3 (time_to_goal_s): value 'nan' is not a finite number"},
      {"duplicated row", dup, "exp_00001.csv:5:2 (trial): trial 2 where trial 3 was expected"},
      {"truncated", trunc, "exp_00001.csv: 2 trials, expected 3"},
      {"extra field", extra, "exp_00001.csv:3: 14 fields, expected 13"},
      {"header", header, "exp_00001.csv:2: header"},
  };
  for (const Case& c : cases) {
    test::write_file(part, c.text);
    expect_refused(base + " --resume", 2, c.message, out);
  }
  test::write_file(part, good);
  EXPECT_EQ(test::run_cli(base + " --resume"), 0);
}

TEST(Readable, InvisibleCharactersAndLongValuesAreShown) {
  test::TempDir tmp;
  test::write_file(tmp.str("bom.ini"), "\xEF\xBB\xBF[sweep]\nexperiments = 2\ntrials = 2\n");
  expect_refused("sweep --config " + tmp.str("bom.ini") + " --out " + tmp.str("o"), 2, "bom.ini:1: the file starts with a byte-order mark ('\\uFEFF[sweep]')",
                 tmp.str());
  test::write_file(tmp.str("tab.ini"), kSweepHead + "[set]\nreplay.enabled = tr\tue\n");
  expect_refused("sweep --config " + tmp.str("tab.ini") + " --out " + tmp.str("o"), 2, "value 'tr\\tue' is not one of", tmp.str());
  test::write_file(tmp.str("nbsp.ini"), kSweepHead + "[set]\nlearn.eta = 0.1\xC2\xA0\n");
  expect_refused("sweep --config " + tmp.str("nbsp.ini") + " --out " + tmp.str("o"), 2, "value '0.1\\u00A0'", tmp.str());
  expect_refused("run --experiments 1 --trials 1 --set learn.eta=" + std::string(500, '7') + " --out " + tmp.str("o"), 2,
                 "... (500 bytes)", tmp.str());
}

// ---------------------------------------------------------------------------------------------
// rerun checks what it repeats.

TEST(Rerun, ChangedInputsAndSelfCallingManifestsAreRefused) {
  test::TempDir tmp;
  test::write_file(tmp.str("p.ini"), "[learn]\neta = 0.05\n");
  test::write_file(tmp.str("c.ini"), "[learn]\ntau_e = 0.5\n");
  ASSERT_EQ(test::run_cli("run --experiments 1 --trials 1" + kFast + " --preset " + tmp.str("p.ini") + " --config " +
                          tmp.str("c.ini") + " --out " + tmp.str("a")),
            0);
  const std::string manifest = slurp(tmp.str("a/manifest.json"));
  EXPECT_NE(manifest.find("\"preset_sha256\""), std::string::npos);
  EXPECT_NE(manifest.find("\"config_sha256\""), std::string::npos);
  ASSERT_EQ(test::run_cli("rerun --manifest " + tmp.str("a/manifest.json") + " --out " + tmp.str("b")), 0);
  EXPECT_EQ(slurp(tmp.str("a/trials.csv")), slurp(tmp.str("b/trials.csv")));
  // A changed preset or config file: refused before anything runs.
  test::write_file(tmp.str("c.ini"), "[learn]\ntau_e = 0.6\n");
  expect_refused("rerun --manifest " + tmp.str("a/manifest.json") + " --out " + tmp.str("c"), 2, "c.ini' has changed since the run",
                 tmp.str());
  test::write_file(tmp.str("c.ini"), "[learn]\ntau_e = 0.5\n");
  test::write_file(tmp.str("p.ini"), "[learn]\neta = 0.06\n");
  expect_refused("rerun --manifest " + tmp.str("a/manifest.json") + " --out " + tmp.str("c"), 2, "p.ini' has changed since the run",
                 tmp.str());
  test::write_file(tmp.str("p.ini"), "[learn]\neta = 0.05\n");
  // A manifest that names rerun itself, one that is not JSON, and one without argv.
  test::write_file(tmp.str("self.json"), "{\"argv\": [\"revreplay\", \"rerun\", \"--manifest\", \"" + tmp.str("self.json") + "\"]}");
  expect_refused("rerun --manifest " + tmp.str("self.json") + " --out " + tmp.str("c"), 2, "names 'rerun'", tmp.str());
  test::write_file(tmp.str("bad.json"), "{\"argv\": [\"revreplay\", \"run\"");
  expect_refused("rerun --manifest " + tmp.str("bad.json") + " --out " + tmp.str("c"), 2, "not valid JSON", tmp.str());
  test::write_file(tmp.str("big.json"), "{\"argv\": [\"revreplay\", \"run\"], \"seed\": 1e400}");  // found by fuzz_manifest
  expect_refused("rerun --manifest " + tmp.str("big.json") + " --out " + tmp.str("c"), 2, "not valid JSON", tmp.str());
  test::write_file(tmp.str("none.json"), "{\"tool\": \"revreplay\"}");
  expect_refused("rerun --manifest " + tmp.str("none.json") + " --out " + tmp.str("c"), 2, "no \"argv\"", tmp.str());
  // The rerun's own --out is owned like any other.
  expect_refused("rerun --manifest " + tmp.str("a/manifest.json") + " --out " + tmp.str("b"), 2, "is not empty", tmp.str());
}
