// Never lose a user's files, never mix results (issue 21): one suite per class, each with the
// reported reproducer and a property-style test that tries variations of it (other commands,
// other spellings, other moments).
//   Own       --force replaces only revreplay's outputs, checks everything first, deletes only
//             revreplay's files; every written path stays inside --out; --resume only continues
//             an output of the same command
//   Commit    staged outputs and the commit point: a signal at any moment leaves the old state or
//             the new one; SIGHUP, a closed stderr, a child process
//   Repeat    no abbreviated options; rerun runs the normalised command of a sealed manifest; a
//             key or value given twice is refused wherever it can be given
//   Meaning   geometry, body and step size checked before anything is written; parts checked for
//             ranges; recording mode in the provenance; integers range-checked; the environment
//             never overrides an option
//   Edges     a full disk under HDF5, a thread limit, the messages for odd files
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/mount.h>
#include <sys/stat.h>

#include <algorithm>
#include <cfloat>
#include <chrono>
#include <cmath>
#include <fstream>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <sstream>
#include <thread>

#include "common/reduce.hpp"
#include "io/csv.hpp"
#include "io/manifest.hpp"
#include "test_support.hpp"

using namespace revreplay;
namespace fs = std::filesystem;
using test::expect_refused;
using test::slurp;
using test::tree;
using test::write_file;

namespace {

const std::string kFast = " --body kinematic --integrator euler --quiet";
const std::string kRun1 = "run --experiments 1 --trials 1" + kFast;

std::string sweep_file(const std::string& dir, const std::string& extra = "") {
  const std::string path = dir + "/sw.ini";
  write_file(path, "[sweep]\nexperiments = 2\ntrials = 2\nseed = 3\n[set]\nbody.model = kinematic\n"
                   "numerics.integrator = euler\n[grid]\nreplay.enabled = true, false\n" + extra);
  return path;
}

nlohmann::json manifest(const std::string& dir) { return nlohmann::json::parse(slurp(dir + "/manifest.json")); }

// A directory with a user's work in it: a subfolder, a dotfile.
void user_files(const std::string& dir) {
  fs::create_directories(dir + "/docs");
  write_file(dir + "/docs/thesis.tex", "\\chapter{mine}\n");
  write_file(dir + "/.profile", "export A=1\n");
}

std::string traj() { return test::source("validation/trajectories/straight_goal.csv"); }

}  // namespace

// =============================================================================================
// Own only what you wrote.

TEST(Own, ForceRefusesADirectoryRevreplayDidNotWrite) {
  test::TempDir tmp;
  const std::string d = tmp.str("home");
  user_files(d);
  const std::string sw = sweep_file(tmp.str());
  // Every command that takes --force, and every spelling of the directory.
  for (const std::string& spelling : std::vector<std::string>{d, d + "/", d + "/.", d + "/docs/..", d + "//"})
    for (const std::string& cmd : std::vector<std::string>{kRun1, "sweep --quiet --config " + sw, "trace --trajectory " + traj(),
                                   "replay-analysis --runs 0 --tau-es 1 --psi-maxes 4 --lengths 0.5"})
      expect_refused(cmd + " --force --out " + spelling, 2, "is not a revreplay output", d);
  EXPECT_EQ(slurp(d + "/docs/thesis.tex"), "\\chapter{mine}\n");
}

TEST(Own, ForceRefusesAnOutputThatHoldsAnythingElse) {
  test::TempDir tmp;
  const std::string d = tmp.str("r");
  ASSERT_EQ(test::run_cli(kRun1 + " --record-trajectory --out " + d), 0);
  // A user's file anywhere in it: top level, in parts/, in a recording folder; a link; a folder.
  for (const std::string& rel : std::vector<std::string>{"notes.txt", "parts/notes.txt", "trajectories/exp_00000.csv.bak", "parts/x/exp_00000.csv"}) {
    fs::create_directories(fs::path(d + "/" + rel).parent_path());
    write_file(d + "/" + rel, "mine\n");
    expect_refused(kRun1 + " --force --out " + d, 2, "holds files revreplay did not write", d);
    fs::remove(d + "/" + rel);
  }
  fs::remove_all(d + "/parts/x");
  fs::create_symlink("/etc/hostname", d + "/link.csv");
  expect_refused(kRun1 + " --force --out " + d, 2, "link.csv (a symbolic link)", d);
  fs::remove(d + "/link.csv");
  // Clean again: it is replaced, and only its files went.
  ASSERT_EQ(test::run_cli(kRun1 + " --force --out " + d), 0);
  EXPECT_FALSE(fs::exists(d + "/trajectories"));
  EXPECT_TRUE(fs::exists(d + "/trials.csv"));
}

TEST(Own, ForceRefusesAWriterOrAnotherOutputBelow) {
  test::TempDir tmp;
  const std::string p = tmp.str("P2");
  ASSERT_EQ(test::run_cli(kRun1 + " --out " + p), 0);
  // Another output inside it (not running): refused, named.
  ASSERT_EQ(test::run_cli(kRun1 + " --out " + p + "/L1"), 0);
  expect_refused(kRun1 + " --force --out " + p, 2, "holds another revreplay output, 'L1'", p);
  fs::remove_all(p + "/L1");
  // A writer below it: refused while it runs (and then stopped: its finished parts stay).
  const pid_t pid = test::spawn(
      test::split("run --experiments 400 --trials 20 --threads 1 --body kinematic --integrator euler --quiet --out " + p + "/L2"));
  for (int k = 0; k < 5000 && !fs::exists(p + "/L2/.revreplay.lock"); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(1));
  std::string err;
  EXPECT_EQ(test::run_cli(kRun1 + " --force --out " + p, &err), 2);
  EXPECT_NE(err.find("held by a running revreplay"), std::string::npos) << err;
  kill(pid, SIGTERM);
  EXPECT_EQ(test::wait_exit(pid), 128 + SIGTERM);
  EXPECT_TRUE(fs::exists(p + "/L2/trials.csv"));
}

TEST(Own, ForceRefusesWhenAnInputLivesInside) {
  test::TempDir tmp;
  const std::string d = tmp.str("r");
  ASSERT_EQ(test::run_cli(kRun1 + " --record-trajectory --out " + d), 0);
  // The recorded trajectory (a file revreplay wrote) is the input of a trace into the same place.
  fs::copy_file(traj(), d + "/trajectories/exp_00001.csv");
  expect_refused("trace --trajectory " + d + "/trajectories/exp_00001.csv --force --out " + d, 2, "holds the input", d);
  // merge --force with the shards inside --out: refused before anything is removed.
  const std::string sw = sweep_file(tmp.str());
  const std::string P = tmp.str("P");
  ASSERT_EQ(test::run_cli("sweep --quiet --config " + sw + " --shard 1/2 --out " + P + "/s1"), 0);
  ASSERT_EQ(test::run_cli("sweep --quiet --config " + sw + " --shard 2/2 --out " + P + "/s2"), 0);
  expect_refused("merge --config " + sw + " --out " + P + " --force " + P + "/s1 " + P + "/s2", 2, "", P);
  EXPECT_TRUE(fs::exists(P + "/s1/provenance.json"));
  EXPECT_TRUE(fs::exists(P + "/s2/provenance.json"));
  // A shard that is --out itself (any spelling).
  for (const std::string& out : std::vector<std::string>{P + "/s1", P + "/s1/", P + "/s2/../s1"})
    expect_refused("merge --config " + sw + " --out " + out + " --force " + P + "/s1 " + P + "/s2", 2, "holds the input",
                   P + "/s1");
}

TEST(Own, EverySweepPathStaysInsideOut) {
  test::TempDir tmp;
  fs::create_directories(tmp.str("elsewhere"));
  write_file(tmp.str("elsewhere/my.ini"), slurp(test::source("models/reference.ini")));
  write_file(tmp.str("elsewhere/.hidden.ini"), slurp(test::source("models/reference.ini")));
  const std::string rel = fs::relative(tmp.str("elsewhere"), fs::current_path()).string();
  // Preset paths that climb out (one of them hidden), condition names with a slash and a
  // backslash: each directory is one child of --out.
  write_file(tmp.str("sw.ini"), "[sweep]\nexperiments = 1\ntrials = 1\npresets = " + rel + "/my.ini, " + rel +
                                    "/../elsewhere/.hidden.ini\n[set]\nbody.model = kinematic\nnumerics.integrator = euler\n"
                                    "[condition.x/y]\nlearn.eta = 0.5\n[condition.a\\b]\nlearn.eta = 0.25\n");
  const std::string out = tmp.str("out");
  ASSERT_EQ(test::run_cli("sweep --quiet --config " + tmp.str("sw.ini") + " --out " + out), 0);
  std::set<std::string> dirs;
  for (const auto& e : fs::directory_iterator(out))
    if (e.is_directory()) dirs.insert(e.path().filename().string());
  EXPECT_EQ(dirs, (std::set<std::string>{"my__x_y", "my__a_b", "_hidden__x_y", "_hidden__a_b"}));
  std::size_t n = 0;
  for (const auto& e : fs::recursive_directory_iterator(tmp.str("elsewhere"))) n += e.is_regular_file() ? 1 : 0;
  EXPECT_EQ(n, 2u) << "a sweep wrote outside --out";
  // Two conditions that clean to one name are refused.
  write_file(tmp.str("dup.ini"), "[sweep]\nexperiments = 1\ntrials = 1\n[condition.x/y]\nlearn.eta = 0.5\n"
                                 "[condition.x_y]\nlearn.eta = 0.25\n");
  expect_refused("sweep --quiet --config " + tmp.str("dup.ini") + " --out " + tmp.str("o2"), 2, "appears twice", tmp.str("o2"));
  // A condition without a name: '[condition.]' (Boost read its keys as a condition 'learn' with a
  // key 'eta', reported at line 0), or an empty part anywhere in a section's name.
  for (const std::string header : {"[condition.]", "[.condition]", "[condition..x]"}) {
    write_file(tmp.str("empty.ini"), "[sweep]\nexperiments = 1\ntrials = 1\n" + header + "\nlearn.eta = 0.5\n");
    expect_refused("sweep --quiet --config " + tmp.str("empty.ini") + " --out " + tmp.str("o3"), 2,
                   "empty.ini:4: section header '" + header + "' has an empty name part", tmp.str("o3"));
  }
}

TEST(Own, ResumeContinuesOnlyAnOutputOfTheSameCommand) {
  test::TempDir tmp;
  const std::string sw = sweep_file(tmp.str());
  const std::map<std::string, std::string> makers = {
      {"run", kRun1},
      {"sweep", "sweep --quiet --config " + sw},
      {"trace", "trace --trajectory " + traj()},
      {"accuracy", "accuracy --quiet --trajectory " + traj() + " --dts 0.01 --rtols 1e-4"},
  };
  for (const auto& [name, cmd] : makers) ASSERT_EQ(test::run_cli(cmd + " --out " + tmp.str(name)), 0) << name;
  // Every resumable command into every other command's output.
  for (const std::string& resumer : std::vector<std::string>{"run", "sweep"})
    for (const auto& [name, cmd] : makers) {
      if (name == resumer) continue;
      expect_refused(makers.at(resumer) + " --resume --out " + tmp.str(name), 2,
                     "is the output of `revreplay " + name + "`", tmp.str(name));
    }
  // A directory with files but no marker and no provenance.
  fs::create_directories(tmp.str("plain"));
  write_file(tmp.str("plain/a.csv"), "x\n");
  expect_refused(kRun1 + " --resume --out " + tmp.str("plain"), 2, "is not a revreplay output", tmp.str("plain"));
}

// =============================================================================================
// Transactions and signals.

TEST(Commit, ASignalAtAnyMomentOfAMergeLeavesTheOldStateOrTheNew) {
  test::TempDir tmp;
  const std::string sw = sweep_file(tmp.str(), "learn.eta = 0.01, 0.1, 1\n");
  ASSERT_EQ(test::run_cli("sweep --quiet --config " + sw + " --shard 1/2 --out " + tmp.str("s1")), 0);
  ASSERT_EQ(test::run_cli("sweep --quiet --config " + sw + " --shard 2/2 --out " + tmp.str("s2")), 0);
  const std::string m = tmp.str("m");
  const std::string merge = "merge --config " + sw + " --out " + m + " --force ";
  // The old state: an incomplete merge (exit 4); the new: both shards.
  ASSERT_EQ(test::run_cli(merge + tmp.str("s1")), 4);
  ASSERT_EQ(test::run_cli(merge + tmp.str("s1") + " " + tmp.str("s2")), 0);
  const std::string full = slurp(m + "/trials_all.csv");
  std::mt19937 rng(7);
  int interrupted = 0, finished = 0;
  for (int trial = 0; trial < 40; ++trial) {
    fs::remove_all(m);
    ASSERT_EQ(test::run_cli(merge + tmp.str("s1")), 4);
    const auto before = tree(m);
    const pid_t pid = test::spawn(test::split(merge + tmp.str("s1") + " " + tmp.str("s2")));
    std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 60000)(rng)));
    const int sig = trial % 3 == 0 ? SIGTERM : trial % 3 == 1 ? SIGINT : SIGHUP;
    kill(pid, sig);
    const int code = test::wait_exit(pid);
    const auto now = tree(m);
    if (code == 0) {
      ++finished;
      EXPECT_EQ(slurp(m + "/trials_all.csv"), full);
    } else {
      ++interrupted;
      EXPECT_EQ(code, 128 + sig);
      // The old state, to the byte (the manifest included).
      EXPECT_EQ(now, before) << "signal " << sig << " after a random delay left a mixture";
    }
    EXPECT_FALSE(fs::exists(m + "/.revreplay.lock"));
  }
  EXPECT_GT(interrupted, 0);
}

TEST(Commit, ASignalAtTheEndOfARunIsReportedOrComesTooLate) {
  test::TempDir tmp;
  std::mt19937 rng(11);
  for (int trial = 0; trial < 30; ++trial) {
    const std::string out = tmp.str() + "/r" + std::to_string(trial);
    const pid_t pid = test::spawn(test::split("run --experiments 4 --trials 3 --body kinematic --integrator euler --quiet --out " + out));
    std::this_thread::sleep_for(std::chrono::microseconds(std::uniform_int_distribution<int>(0, 80000)(rng)));
    kill(pid, trial % 2 ? SIGTERM : SIGHUP);
    const int code = test::wait_exit(pid);
    if (!fs::exists(out + "/manifest.json")) {  // before the run began: nothing of it was written
      EXPECT_EQ(code, 128 + (trial % 2 ? SIGTERM : SIGHUP));
      continue;
    }
    const bool flagged = manifest(out)["run"]["interrupted"].get<bool>();
    // Exit code, manifest and files agree.
    EXPECT_EQ(code == 0, !flagged) << "exit " << code;
    if (code == 0) {
      EXPECT_EQ(manifest(out)["run"]["completed"].get<int>(), 4);
    }
    for (const auto& e : fs::recursive_directory_iterator(out))
      EXPECT_NE(e.path().extension(), ".tmp") << e.path();
    EXPECT_FALSE(fs::exists(out + "/.revreplay.lock"));
  }
}

TEST(Commit, AClosedStderrDoesNotKillARun) {
  test::TempDir tmp;
  const std::string out = tmp.str("r");
  const std::string cmd = test::binary() + " run --experiments 2 --trials 2 --body kinematic --integrator euler --out " + out +
                          " 2>&1 | true; exit ${PIPESTATUS[0]}";
  const int rc = std::system(("bash -c '" + cmd + "'").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 0);
  EXPECT_TRUE(fs::exists(out + "/trials.csv"));
}

TEST(Commit, AnimateStopsItsChildAndPromisesOnlyWhatIsThere) {
  test::TempDir tmp;
  // A stand-in for the Python script: it records the signal it gets, and writes (or not) its file.
  const std::string run = tmp.str("run");
  fs::create_directories(run + "/activity");
  write_file(run + "/activity/exp_00000.csv", "trial\n");
  write_file(run + "/manifest.json", "{}\n");
  const std::string fake = tmp.str("fake.sh");
  write_file(fake, "#!/bin/bash\n# args: script --run R ... --out FILE\nout=\"${@: -1}\"\n"
                   "trap 'echo $1 > " + tmp.str("got") + "; exit 143' TERM\ntrap 'echo INT > " + tmp.str("got") +
                       "; exit 130' INT\ntouch " + tmp.str("started") + "\n"
                       "case \"$MODE\" in sleep) for i in $(seq 1 400); do sleep 0.05; done;; silent) exit 0;; *) echo x > \"$out\";; esac\n");
  fs::permissions(fake, fs::perms::owner_all);
  setenv("REVREPLAY_PYTHON", fake.c_str(), 1);
  const std::string args = "animate --run " + run + " --trial 1 --out " + tmp.str("a.gif");
  setenv("MODE", "silent", 1);
  std::string err;
  EXPECT_EQ(test::run_cli(args, &err), 1);
  EXPECT_NE(err.find("did not write"), std::string::npos) << err;
  setenv("MODE", "write", 1);
  EXPECT_EQ(test::run_cli(args), 0);
  EXPECT_TRUE(fs::exists(tmp.str("a.gif")));
  fs::remove(tmp.str("a.gif"));
  setenv("MODE", "sleep", 1);
  for (int sig : {SIGTERM, SIGINT}) {
    fs::remove(tmp.str("got"));
    fs::remove(tmp.str("started"));
    const pid_t pid = test::spawn(test::split(args));
    // Once the stand-in has set its traps (a loaded or sanitised build starts slowly).
    for (int k = 0; k < 2000 && !fs::exists(tmp.str("started")); ++k) std::this_thread::sleep_for(std::chrono::milliseconds(10));
    ASSERT_TRUE(fs::exists(tmp.str("started")));
    const auto t0 = std::chrono::steady_clock::now();
    kill(pid, sig);  // the parent alone
    EXPECT_EQ(test::wait_exit(pid), 128 + sig);
    EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(5));
    EXPECT_TRUE(fs::exists(tmp.str("got"))) << "the child never got signal " << sig;
    EXPECT_FALSE(fs::exists(tmp.str("a.gif")));
  }
  unsetenv("MODE");
  unsetenv("REVREPLAY_PYTHON");
}

TEST(Commit, ASignalIsHonouredWithinASecondWhereverTheTimeGoes) {
  // Through the real handler: a trace whose rows are 1e9 s apart (one long integration) and a run
  // whose ODE body takes 1e7 substeps per control period (sim_stop_test measures the flag alone).
  test::TempDir tmp;
  write_file(tmp.str("gap.csv"), "t,x,y,theta,reward\n0,-0.7,0,0,0\n1e9,-0.7,0,0,0\n");
  const std::vector<std::string> cmds = {
      "trace --trajectory " + tmp.str("gap.csv") + " --sample-dt 1e8 --out " + tmp.str("t1"),
      "trace --trajectory " + tmp.str("gap.csv") + " --sample-dt 1e8 --integrator euler --preset paper --out " + tmp.str("t2"),
      "run --experiments 1 --trials 1 --body ode --integrator euler --set body.physics_dt=1e-9 --quiet --out " + tmp.str("r1"),
      "run --experiments 1 --trials 1 --body ode --integrator cvode --set body.physics_dt=1e-9 --quiet --out " + tmp.str("r2")};
  for (const std::string& cmd : cmds) {
    const pid_t pid = test::spawn(test::split(cmd));
    std::this_thread::sleep_for(std::chrono::milliseconds(700));  // well into the work
    const auto t0 = std::chrono::steady_clock::now();
    kill(pid, SIGTERM);
    EXPECT_EQ(test::wait_exit(pid), 128 + SIGTERM) << cmd;
    EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 1.0) << cmd;
  }
  EXPECT_FALSE(fs::exists(tmp.str("t1")));
  EXPECT_FALSE(fs::exists(tmp.str("t2")));
}

// =============================================================================================
// Exact repetition.

TEST(Repeat, AbbreviatedOptionsAreRefusedByEveryCommand) {
  test::TempDir tmp;
  const std::string sw = sweep_file(tmp.str());
  for (const std::string& cmd : std::vector<std::string>{kRun1 + " --forc", kRun1 + " --experi 1", kRun1 + " --tau 0.1", "sweep --config " + sw + " --forc",
                                 "trace --trajectory " + traj() + " --form hdf5", "merge --config " + sw + " --forc x",
                                 "rerun --manifest x --forc", "params --mark"})
    expect_refused(cmd + " --out " + tmp.str("o"), 2, "unrecognised option", tmp.str("o"));
  EXPECT_FALSE(fs::exists(tmp.str("o")));
}

TEST(Repeat, RerunRunsTheNormalisedCommandAndNeverForcesOnItsOwn) {
  test::TempDir tmp;
  const std::string a = tmp.str("ab3");
  ASSERT_EQ(test::run_cli(kRun1 + " --out " + a), 0);
  ASSERT_EQ(test::run_cli(kRun1 + " --force --out " + a), 0);  // the manifest now records --force
  const auto argv = manifest(a)["normalised_argv"].get<std::vector<std::string>>();
  EXPECT_NE(std::find(argv.begin(), argv.end(), "--force"), argv.end());
  EXPECT_NE(std::find(argv.begin(), argv.end(), "--experiments=1"), argv.end());
  // A victim with files: rerun without --force refuses and changes nothing.
  const std::string v = tmp.str("victim");
  ASSERT_EQ(test::run_cli(kRun1 + " --experiments 2 --out " + v), 2);  // (given twice: refused)
  ASSERT_EQ(test::run_cli("run --experiments 2 --trials 1" + kFast + " --out " + v), 0);
  expect_refused("rerun --manifest " + a + "/manifest.json --out " + v, 2, "is not empty", v);
  // Into a new directory: the same bytes.
  ASSERT_EQ(test::run_cli("rerun --manifest " + a + "/manifest.json --out " + tmp.str("b")), 0);
  EXPECT_EQ(slurp(tmp.str("b/trials.csv")), slurp(a + "/trials.csv"));
}

TEST(Repeat, RerunRefusesAnEditedManifestAndSaysWhenTheBuildDiffers) {
  test::TempDir tmp;
  const std::string a = tmp.str("a");
  ASSERT_EQ(test::run_cli(kRun1 + " --out " + a), 0);
  const std::string text = slurp(a + "/manifest.json");
  // Any edit: a value, a key, the seal itself.
  for (const auto& [from, to] : std::vector<std::pair<std::string, std::string>>{
           {"\"seed\": 1", "\"seed\": 2"}, {"--trials=1", "--trials=2"}, {"\"manifest_sha256\":\"", "\"manifest_sha256\":\"0"}}) {
    std::string edited = text;
    const auto at = edited.find(from);
    ASSERT_NE(at, std::string::npos) << from;
    edited.replace(at, from.size(), to);
    write_file(tmp.str("e.json"), edited);
    expect_refused("rerun --manifest " + tmp.str("e.json") + " --out " + tmp.str("c"), 2, tmp.str("e.json") + ":", tmp.str("c"));
  }
  // A valid seal over another build: it runs, and says so.
  nlohmann::ordered_json j = nlohmann::ordered_json::parse(text);
  j.erase("manifest_sha256");
  j["build"]["version"] = "0.0.1";
  write_file(tmp.str("old.json"), io::seal(j.dump()));
  std::string err;
  ASSERT_EQ(test::run_cli("rerun --manifest " + tmp.str("old.json") + " --out " + tmp.str("d"), &err), 0);
  EXPECT_NE(err.find("written by revreplay 0.0.1"), std::string::npos) << err;
}

TEST(Repeat, AKeyOrValueGivenTwiceIsRefusedWhereverItCanBeGiven) {
  test::TempDir tmp;
  write_file(tmp.str("c1.ini"), "[learn]\neta = 0.5\n");
  write_file(tmp.str("c2.ini"), "[learn]\neta = 0.25\n");
  const std::string o = tmp.str("o");
  for (const std::string& twice : std::vector<std::string>{" --set learn.eta=1 --set learn.eta=2", " --set learn.eta=1 --eta 2",
                                   " --set ' learn.eta'=1 --set learn.eta=1", " --config " + tmp.str("c1.ini") + " --eta 2",
                                   " --config " + tmp.str("c1.ini") + " --config " + tmp.str("c2.ini"),
                                   " --body ode --set body.model=kinematic", " --seed 1 --seed 1"})
    expect_refused(kRun1 + twice + " --out " + o, 2, "", o);
  // In a sweep: --set twice, a grid value twice by meaning, an empty grid entry, a preset twice.
  const std::string sw = sweep_file(tmp.str());
  expect_refused("sweep --config " + sw + " --set learn.eta=1 --set learn.eta=2 --out " + o, 2, "both set 'learn.eta'", o);
  for (const std::string& grid : std::vector<std::string>{"learn.tau_e = 0.04, 0.040\n", "learn.tau_e = 4e-2, 0.04\n", "learn.tau_e = 0.04, 1,\n",
                                  "learn.tau_e = 0.04,,1\n", "inhibition.enabled = true, on\n"}) {
    write_file(tmp.str("g.ini"), "[sweep]\nexperiments = 1\ntrials = 1\n[grid]\n" + grid);
    expect_refused("sweep --config " + tmp.str("g.ini") + " --out " + o, 2, "g.ini:5", o);
  }
  write_file(tmp.str("p.ini"), "[sweep]\nexperiments = 1\ntrials = 1\npresets = reference, paper, reference\n");
  expect_refused("sweep --config " + tmp.str("p.ini") + " --out " + o, 2, "twice", o);
  EXPECT_FALSE(fs::exists(o));
}

// =============================================================================================
// Meaning checked before anything is written.

TEST(Meaning, GeometryBodyAndStepAreCheckedBeforeAnyFile) {
  test::TempDir tmp;
  const std::string o = tmp.str("o");
  const std::vector<std::pair<std::string, std::string>> bad = {
      {"--set start.first_x=5", "start.first_x"},
      {"--set start.first_x=0.86 --set start.first_y=0.3", "start.first_x"},
      {"--set goal.x=2", "goal square"},
      {"--set goal.x=0.95 --set goal.half_width=0.03", "goal square"},
      {"--set task.kind=reversal --set goal.moved_x=0.95", "goal"},
      {"--body ode --set body.physics_dt=1", "body.physics_dt"},
      {"--body ode --set body.wheel_track=1e-9", "body.wheel_track"},
      {"--set body.sonar_offset=10", "body.sonar_offset"},
      {"--set arena.radius=0.12", "arena.radius"},
      {"--set numerics.dt=1e-300", "numerics.dt"},
      {"--set numerics.dt=0.9", "decision.interval"},
  };
  for (const auto& [set, key] : bad) {
    const bool ode = set.find("--body ode") != std::string::npos;
    const std::string base = "run --experiments 1 --trials 1 --quiet --integrator euler" + std::string(ode ? "" : " --body kinematic");
    expect_refused(base + " " + set + " --out " + o, 2, key, o);
    EXPECT_FALSE(fs::exists(o)) << set;
    // The same in a sweep's [set].
    std::string ini = "[sweep]\nexperiments = 1\ntrials = 1\n[set]\nnumerics.integrator = euler\n";
    ini += ode ? "body.model = ode\n" : "body.model = kinematic\n";
    for (const auto& tok : test::split(set))
      if (tok != "--set" && tok != "--body" && tok != "ode") ini += tok.substr(0, tok.find('=')) + " = " + tok.substr(tok.find('=') + 1) + "\n";
    write_file(tmp.str("s.ini"), ini);
    expect_refused("sweep --quiet --config " + tmp.str("s.ini") + " --out " + o, 2, key, o);
    EXPECT_FALSE(fs::exists(o)) << set;
  }
}

TEST(Meaning, PartsAreCheckedForRangesNotOnlySyntax) {
  test::TempDir tmp;
  const std::string a = tmp.str("a");
  ASSERT_EQ(test::run_cli("run --experiments 2 --trials 2" + kFast + " --out " + a), 0);
  const std::string part = slurp(a + "/parts/exp_00001.csv");
  // Row 1 of experiment 1 is line 3: experiment,trial,time,timed_out,wall_hits,rwf,mag,replays,robot,pinned
  const std::vector<std::pair<int, std::string>> bad = {{3, "-5"}, {5, "-3"}, {6, "7"}, {7, "-1"}, {8, "-2"}, {9, "-1"}, {10, "-0.5"},
                                                       {3, "1e9"}};
  for (const auto& [col, value] : bad) {
    std::istringstream is(part);
    std::string line, out;
    for (int n = 1; std::getline(is, line); ++n) {
      if (n == 3) {
        std::vector<std::string> f;
        std::stringstream ls(line);
        for (std::string x; std::getline(ls, x, ',');) f.push_back(x);
        f[std::size_t(col - 1)] = value;
        line.clear();
        for (std::size_t i = 0; i < f.size(); ++i) line += (i ? "," : "") + f[i];
      }
      out += line + "\n";
    }
    write_file(a + "/parts/exp_00001.csv", out);
    expect_refused("run --experiments 2 --trials 2" + kFast + " --resume --out " + a, 2,
                   "exp_00001.csv:3:" + std::to_string(col), a);
  }
  // A timed-out row whose time is not the time-out (column 4 set to 1: the time is wrong).
  std::string timed = part;
  const auto row = timed.find('\n', timed.find('\n') + 1) + 1;  // line 3
  std::size_t comma = row;
  for (int k = 0; k < 3; ++k) comma = timed.find(',', comma) + 1;
  timed.replace(comma, 1, "1");
  write_file(a + "/parts/exp_00001.csv", timed);
  expect_refused("run --experiments 2 --trials 2" + kFast + " --resume --out " + a, 2, "is not the time-out", a);
}

TEST(Meaning, TheRecordingModeIsPartOfTheProvenance) {
  test::TempDir tmp;
  const std::string a = tmp.str("a");
  const std::string base = "run --trials 1 --body kinematic --integrator cvode --quiet --out " + a;
  ASSERT_EQ(test::run_cli(base + " --experiments 2 --record-activity"), 0);
  for (const std::string& other : std::vector<std::string>{"", " --record-activity --activity-dt 0.02", " --record-activity --format hdf5",
                                   " --record-activity --record-trajectory"})
    expect_refused(base + other + " --resume --experiments 3", 2, "run.", a);
  EXPECT_EQ(manifest(a)["run"]["record_activity"].get<bool>(), true);
}

TEST(Meaning, IntegersAreRangeCheckedWhereTheyAreParsed) {
  test::TempDir tmp;
  const std::string o = tmp.str("o");
  for (const std::string& bad : std::vector<std::string>{" --seed -1", " --seed 18446744073709551615", " --seed 9223372036854775808", " --seed 1e3",
                                 " --seed ' 5'", " --trials 2.7", " --experiments 99999999999", " --threads 0",
                                 " --threads 99999999999", " --trials 0"})
    expect_refused("run --quiet" + kFast + bad + " --out " + o, 2, "", o);
  EXPECT_FALSE(fs::exists(o));
  EXPECT_EQ(test::run_cli("run --experiments 1 --trials 1 --seed 9223372036854775807" + kFast + " --out " + o), 0);
  EXPECT_EQ(manifest(o)["seed"].get<long long>(), 9223372036854775807LL);
}

TEST(Meaning, TheEnvironmentNeverOverridesAnExplicitOption) {
  test::TempDir tmp;
  setenv("SLURM_CPUS_PER_TASK", "lots", 1);
  EXPECT_EQ(test::run_cli(kRun1 + " --threads 2 --out " + tmp.str("a")), 0);
  EXPECT_EQ(manifest(tmp.str("a"))["run"]["threads_from"].get<std::string>(), "--threads");
  expect_refused(kRun1 + " --out " + tmp.str("b"), 2, "SLURM_CPUS_PER_TASK", tmp.str("b"));
  EXPECT_EQ(test::run_cli("run --help"), 0);
  unsetenv("SLURM_CPUS_PER_TASK");
}

// =============================================================================================
// Edges: full disks, limits, odd files.

TEST(Edges, AFullDiskUnderHdf5IsAnErrorNotACrash) {
  test::TempDir tmp;
  const std::string mnt = tmp.str("full");
  fs::create_directories(mnt);
  if (::mount("tmpfs", mnt.c_str(), "tmpfs", 0, "size=256k") != 0) GTEST_SKIP() << "cannot mount a small tmpfs here";
  std::string err;
  EXPECT_EQ(test::run_cli("trace --trajectory " + test::source("validation/trajectories/accuracy.csv") +
                              " --integrator euler --format hdf5 --out " + mnt + "/t", &err), 1) << err;
  EXPECT_NE(err.find("No space left"), std::string::npos) << err;
  EXPECT_FALSE(fs::exists(mnt + "/t"));
  EXPECT_EQ(test::run_cli("run --experiments 1 --trials 5" + kFast + " --record-activity --format hdf5 --out " + mnt + "/r", &err), 1)
      << err;
  EXPECT_FALSE(fs::exists(mnt + "/r/.revreplay.lock"));
  ::umount(mnt.c_str());
}

TEST(Edges, AThreadLimitIsReportedAndTheLockReleased) {
#if defined(__SANITIZE_ADDRESS__)
  GTEST_SKIP() << "AddressSanitizer reserves more address space than the limit this test sets";
#endif
  test::TempDir tmp;
  const std::string out = tmp.str("r");
  const std::string cmd = "ulimit -v 400000; exec " + test::binary() + " run --experiments 200 --trials 1" + kFast +
                          " --threads 200 --out " + out + " 2> " + tmp.str("err");
  const int rc = std::system(("bash -c '" + cmd + "'").c_str());
  EXPECT_EQ(WEXITSTATUS(rc), 1);
  EXPECT_NE(slurp(tmp.str("err")).find("cannot start worker thread"), std::string::npos) << slurp(tmp.str("err"));
  EXPECT_FALSE(fs::exists(out + "/.revreplay.lock"));
}

TEST(Edges, OddFilesGetMessagesThatSayWhatIsWrong) {
  test::TempDir tmp;
  const std::string a = tmp.str("a");
  ASSERT_EQ(test::run_cli("run --experiments 2 --trials 1" + kFast + " --out " + a), 0);
  // A part with CRLF line ends.
  std::string part = slurp(a + "/parts/exp_00001.csv"), crlf;
  for (char c : part) crlf += c == '\n' ? std::string("\r\n") : std::string(1, c);
  write_file(a + "/parts/exp_00001.csv", crlf);
  expect_refused("run --experiments 2 --trials 1" + kFast + " --resume --out " + a, 2, "CRLF", a);
  // A pipe as a part: refused at once, not read forever (and left alone).
  fs::remove(a + "/parts/exp_00001.csv");
  ASSERT_EQ(mkfifo((a + "/parts/exp_00001.csv").c_str(), 0644), 0);
  const auto t0 = std::chrono::steady_clock::now();
  std::string err;
  EXPECT_EQ(test::run_cli("run --experiments 2 --trials 1" + kFast + " --resume --out " + a, &err), 2);
  EXPECT_NE(err.find("not a regular file"), std::string::npos) << err;
  EXPECT_LT(std::chrono::steady_clock::now() - t0, std::chrono::seconds(20));
  EXPECT_TRUE(fs::is_fifo(a + "/parts/exp_00001.csv"));
  // A section header with a space, a UTF-16 file.
  write_file(tmp.str("c.ini"), "[learn ]\ntau_e = 0.5\n");
  expect_refused(kRun1 + " --config " + tmp.str("c.ini") + " --out " + tmp.str("o"), 2, "c.ini:1: section header", tmp.str("o"));
  write_file(tmp.str("u.ini"), std::string("\xFF\xFE[\0l\0e\0", 8));
  expect_refused(kRun1 + " --config " + tmp.str("u.ini") + " --out " + tmp.str("o"), 2, "UTF-16", tmp.str("o"));
  write_file(tmp.str("u.csv"), std::string("\xFF\xFEt\0,\0", 6));
  expect_refused("trace --trajectory " + tmp.str("u.csv") + " --out " + tmp.str("o"), 2, "UTF-16", tmp.str("o"));
  // Commands without --resume do not suggest it.
  fs::create_directories(tmp.str("full"));
  write_file(tmp.str("full/x"), "x");
  for (const std::string& cmd : std::vector<std::string>{"trace --trajectory " + traj(), "accuracy --trajectory " + traj()}) {
    EXPECT_EQ(test::run_cli(cmd + " --out " + tmp.str("full"), &err), 2);
    EXPECT_EQ(err.find("--resume"), std::string::npos) << err;
  }
}

namespace {

// Weights as io::read_weights returns them: column-major, place cell j's 72 weights contiguous.
double w_at(const std::vector<double>& W, std::size_t i, std::size_t j) { return W.at(j * 72 + i); }

double column_norm(const std::vector<double>& W, std::size_t j) {  // scaled: no overflow here either
  double m = 0;
  for (std::size_t i = 0; i < 72; ++i) m = std::max(m, std::fabs(w_at(W, i, j)));
  if (!(m > 0)) return 0;
  double s = 0;
  for (std::size_t i = 0; i < 72; ++i) s += (w_at(W, i, j) / m) * (w_at(W, i, j) / m);
  return m * std::sqrt(s);
}

}  // namespace

TEST(Edges, WeightNormsNeitherOverflowNorUnderflow) {
  // The norm itself: sqrt of the fixed-order sum, bit for bit, for a normal column; the scaled
  // norm where the squares overflow (1e200, a single 1e308) or underflow (1e-200).
  std::vector<double> v(72);
  for (int i = 0; i < 72; ++i) v[std::size_t(i)] = 0.01 * (i + 1);
  const auto at = [&](int i) { return v[std::size_t(i)]; };
  EXPECT_EQ(common::safe_norm(72, at), std::sqrt(common::fixed_sum(72, [&](int i) { return at(i) * at(i); })));
  for (double big : {1e155, 1e200, 1e-170, 1e-200}) {
    for (double& x : v) x = big;
    EXPECT_NEAR(common::safe_norm(72, at) / (big * std::sqrt(72.0)), 1.0, 1e-14) << big;
  }
  std::fill(v.begin(), v.end(), 0.0);
  v[3] = 1e308;
  EXPECT_EQ(common::safe_norm(72, at), 1e308);
  v[3] = DBL_TRUE_MIN;
  EXPECT_EQ(common::safe_norm(72, at), DBL_TRUE_MIN);

  // Through the command line, both loops: columns of 1e155 (the case), a single 1e308,
  // 1e-200 and mixed 1e200 entries come out with unit norm, in their own proportions (they used
  // to collapse to ~1e-10 or to a column of zeros). The published loop normalises a column when
  // it updates it (as the published code does); the continuous model at the start.
  test::TempDir tmp;
  std::string csv;
  for (int i = 0; i < 72; ++i) {
    for (int j = 0; j < 100; ++j) {
      const double w = j == 0 ? (i == 3 ? 1e308 : 0.0) : j == 1 ? 1e-200 : j == 2 ? 1e200 * (1 + i % 3) : 1e155;
      char buf[32];
      std::snprintf(buf, sizeof buf, "%.17g", w);
      if (j) csv += ',';
      csv += buf;
    }
    csv += "\n";
  }
  write_file(tmp.str("w.csv"), csv);
  const std::vector<double> W0 = io::read_weights(tmp.str("w.csv"), test::kAction, test::kPlace);
  for (const std::string integ : {"euler", "cvode"}) {
    const std::string out = tmp.str("t_" + integ);
    std::string err;
    ASSERT_EQ(test::run_cli("trace --trajectory " + test::source("validation/trajectories/winding_two_goals.csv") + " --weights " +
                                tmp.str("w.csv") + " --integrator " + integ + " --out " + out,
                            &err),
              0)
        << err;
    const std::vector<double> W = io::read_weights(out + "/weights_final.csv", test::kAction, test::kPlace);
    ASSERT_EQ(W.size(), 72u * 100u);
    int normalised = 0, huge_normalised = 0;
    for (std::size_t j = 0; j < 100; ++j) {
      for (std::size_t i = 0; i < 72; ++i)
        ASSERT_TRUE(std::isfinite(w_at(W, i, j)) && w_at(W, i, j) >= 0) << integ << " column " << j;
      const double n = column_norm(W, j);
      bool same = true;
      for (std::size_t i = 0; i < 72; ++i) same = same && w_at(W, i, j) == w_at(W0, i, j);
      if (integ == "euler" && same) continue;  // a column the published loop never updated
      EXPECT_NEAR(n, 1.0, 1e-6) << integ << " column " << j;
      ++normalised;
      if (j >= 3) ++huge_normalised;
    }
    EXPECT_GT(huge_normalised, 10) << integ;
    if (integ == "cvode") {
      EXPECT_EQ(normalised, 100);
      EXPECT_NEAR(w_at(W, 3, 0), 1.0, 1e-6);                          // the single 1e308 entry
      EXPECT_NEAR(w_at(W, 10, 1), 1.0 / std::sqrt(72.0), 1e-6);        // 1e-200 everywhere
      EXPECT_NEAR(w_at(W, 1, 2) / w_at(W, 0, 2), 2.0, 1e-6);                 // 1e200 x (1, 2, 3): proportions kept
    }
  }
}
