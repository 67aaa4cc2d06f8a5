// Helpers shared by the unit tests: an in-memory trace sink, paths, running the binary (in the
// foreground or as a child to signal), and snapshots of directories.
#pragma once

#include <fcntl.h>
#include <gtest/gtest.h>
#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "common/errors.hpp"
#include "io/config.hpp"
#include "io/csv.hpp"
#include "model/network.hpp"
#include "sim/closed_loop.hpp"
#include "sim/replay_analysis.hpp"
#include "sim/trace.hpp"

extern char** environ;

namespace revreplay::test {

// The default network's size (place.grid_n = 10, action.count = 72): what the tests written for
// the published network index with. Other sizes: model::Network::n_place() and friends.
inline constexpr int kPlace = model::kDefaultGrid * model::kDefaultGrid;
inline constexpr int kAction = model::kDefaultAction;
inline constexpr int kSyn = kPlace * kAction;

inline std::string source(const std::string& rel) { return std::string(REVREPLAY_SOURCE_DIR) + "/" + rel; }
inline std::string binary() { return REVREPLAY_BINARY; }

inline model::Params preset(const std::string& name, const std::vector<std::string>& overrides = {}) {
  return io::resolve(name, overrides).params;
}

// Relative l2 distance |a - ref| / |ref| (a and ref of the same length).
inline double rel_l2(const std::vector<double>& a, const std::vector<double>& ref) {
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num += (a[i] - ref[i]) * (a[i] - ref[i]);
    den += ref[i] * ref[i];
  }
  return std::sqrt(num / den);
}

// The message with which the reference preset refuses `overrides`, or "(accepted)".
inline std::string reference_error(const std::vector<std::string>& overrides) {
  try {
    preset("reference", overrides);
  } catch (const InputError& e) {
    return e.what();
  }
  return "(accepted)";
}

// Keeps every sample in memory (rates, and everything else for the last sample), for a network
// of n_place place cells and n_action action cells (the default network unless given).
struct MemorySink final : sim::TraceSink {
  explicit MemorySink(int n_place = kPlace, int n_action = kAction) : rates(n_place), np(n_place), na(n_action) {}
  explicit MemorySink(const model::Network& net) : MemorySink(net.n_place(), net.n_action()) {}
  sim::RateSeries rates;
  int np, na;
  std::vector<std::vector<double>> I, psi, D, F, place;
  std::vector<std::vector<double>> ytilde, y;
  std::vector<std::pair<double, std::string>> events;
  void sample(const sim::TraceSample& s) override {
    rates.add(s.t, s.x);
    auto put = [](auto& v, const double* p, int n) { v.emplace_back(p, p + n); };
    put(I, s.I, np);
    put(psi, s.psi, np);
    put(D, s.D, np);
    put(F, s.F, np);
    put(place, s.place_input, np);
    put(ytilde, s.ytilde, na);
    put(y, s.y, na);
  }
  void event(double t, const std::string& name) override { events.emplace_back(t, name); }
  void snapshot(std::size_t, double, const double*, const double*) override {}
  double first(const std::string& name) const {
    for (const auto& [t, n] : events)
      if (n == name) return t;
    return -1;
  }
};

// A temporary directory removed at scope exit.
struct TempDir {
  std::filesystem::path path;
  TempDir() {
    char tmpl[] = "/tmp/revreplay_test_XXXXXX";
    path = mkdtemp(tmpl);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path, ec);
  }
  std::string str(const std::string& rel = "") const { return rel.empty() ? path.string() : (path / rel).string(); }
};

// Run the revreplay binary with args (stderr to a file); returns the exit code.
inline int run_cli(const std::string& args, std::string* err = nullptr) {
  const std::string log = std::filesystem::temp_directory_path() / ("revreplay_cli_" + std::to_string(::getpid()) + ".log");
  const int rc = std::system((binary() + " " + args + " 2> " + log + " > /dev/null").c_str());
  if (err) {
    std::FILE* f = std::fopen(log.c_str(), "rb");
    err->clear();
    if (f) {
      char buf[4096];
      std::size_t n;
      while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) err->append(buf, n);
      std::fclose(f);
    }
  }
  std::filesystem::remove(log);
  return WIFEXITED(rc) ? WEXITSTATUS(rc) : -1;
}

inline std::string slurp(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  return std::string((std::istreambuf_iterator<char>(f)), {});
}

// Splits a command line at spaces (no quoting).
inline std::vector<std::string> split(const std::string& s) {
  std::vector<std::string> v;
  std::string cur;
  for (char c : s + " ") {
    if (c == ' ') {
      if (!cur.empty()) v.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  return v;
}

// Starts the binary with args (stdout/stderr to /dev/null, or stderr to `err_file`); its pid.
inline pid_t spawn(const std::vector<std::string>& args, const std::string& err_file = "/dev/null") {
  std::vector<std::string> all = {binary()};
  all.insert(all.end(), args.begin(), args.end());
  std::vector<char*> argv;
  for (auto& a : all) argv.push_back(a.data());
  argv.push_back(nullptr);
  posix_spawn_file_actions_t fa;
  posix_spawn_file_actions_init(&fa);
  posix_spawn_file_actions_addopen(&fa, 1, "/dev/null", O_WRONLY, 0);
  posix_spawn_file_actions_addopen(&fa, 2, err_file.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
  pid_t pid = 0;
  if (posix_spawn(&pid, argv[0], &fa, nullptr, argv.data(), environ) != 0) pid = -1;
  posix_spawn_file_actions_destroy(&fa);
  return pid;
}

// The exit code, or 128 + the signal that ended it.
inline int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  if (WIFEXITED(status)) return WEXITSTATUS(status);
  if (WIFSIGNALED(status)) return 128 + WTERMSIG(status);
  return -1;
}

// Every file under `dir` (relative path -> bytes); {} if `dir` does not exist.
inline std::map<std::string, std::string> tree(const std::string& dir) {
  std::map<std::string, std::string> out;
  std::error_code ec;
  if (!std::filesystem::exists(dir, ec)) return out;
  for (const auto& e : std::filesystem::recursive_directory_iterator(dir)) {
    const std::string rel = std::filesystem::relative(e.path(), dir).string();
    out[rel + (e.is_directory() ? "/" : "")] = e.is_directory() ? "" : slurp(e.path().string());
  }
  return out;
}

inline void write_file(const std::string& path, const std::string& text) {
  std::ofstream(path, std::ios::binary) << text;
}

// Runs the CLI; expects `code` and `message` in stderr, and the directory `dir` unchanged (its
// file list and bytes).
inline void expect_refused(const std::string& args, int code, const std::string& message, const std::string& dir) {
  const auto before = tree(dir);
  std::string err;
  EXPECT_EQ(run_cli(args, &err), code) << args << "\n" << err;
  EXPECT_NE(err.find(message), std::string::npos) << args << "\nexpected: " << message << "\ngot: " << err;
  EXPECT_EQ(tree(dir), before) << args << ": the directory changed";
}

// Two closed-loop experiments equal in every field of every trial (replays_disrupted aside), and
// in the final weights, to the bit.
inline void expect_same_experiment(const sim::ExperimentResult& a, const sim::ExperimentResult& b) {
  ASSERT_EQ(a.trials.size(), b.trials.size());
  for (std::size_t k = 0; k < a.trials.size(); ++k) {
    const sim::TrialRecord &x = a.trials[k], &y = b.trials[k];
    EXPECT_EQ(x.time_to_goal, y.time_to_goal) << "trial " << x.trial;
    EXPECT_EQ(x.timed_out, y.timed_out);
    EXPECT_EQ(x.wall_hits, y.wall_hits);
    EXPECT_EQ(x.random_walk_fraction, y.random_walk_fraction);
    EXPECT_EQ(x.mean_action_magnitude, y.mean_action_magnitude);
    EXPECT_EQ(x.replays, y.replays);
    EXPECT_EQ(x.robot_time, y.robot_time);
  }
  EXPECT_EQ(a.W_final, b.W_final);
  EXPECT_EQ(a.simulated_seconds, b.simulated_seconds);
}

}  // namespace revreplay::test
