#include "experiment/runner.hpp"

#include <unistd.h>

#include <chrono>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <iostream>
#include <condition_variable>
#include <mutex>
#include <sstream>
#include <thread>

#include "io/csv.hpp"
#include "io/manifest.hpp"
#include "model/errors.hpp"

namespace revreplay::experiment {
namespace fs = std::filesystem;

namespace {

std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};

extern "C" void on_signal(int sig) {
  if (g_stop.load()) std::_Exit(128 + sig);  // a second signal: leave now
  g_signal.store(sig);
  g_stop.store(true);
}

std::string part_name(int k) {
  char b[32];
  std::snprintf(b, sizeof b, "exp_%05d", k);
  return b;
}

std::string num(double v) {
  std::string s;
  io::append_number(s, v);
  return s;
}

}  // namespace

// Parses a part file back into trial records (resume).
bool read_part(const std::string& path, int trials, std::vector<sim::TrialRecord>& out) {
  std::ifstream f(path);
  if (!f) return false;
  std::string line;
  if (!std::getline(f, line) || line != trials_header()) return false;
  out.clear();
  while (std::getline(f, line)) {
    if (line.empty()) continue;
    std::stringstream ss(line);
    std::string tok;
    std::vector<std::string> v;
    while (std::getline(ss, tok, ',')) v.push_back(tok);
    if (v.size() != 10) return false;
    sim::TrialRecord r;
    r.experiment = std::stoi(v[0]);
    r.trial = std::stoi(v[1]);
    r.time_to_goal = std::stod(v[2]);
    r.timed_out = v[3] == "1";
    r.wall_hits = std::stoi(v[4]);
    r.random_walk_fraction = std::stod(v[5]);
    r.mean_action_magnitude = std::stod(v[6]);
    r.replays = std::stoi(v[7]);
    r.robot_time = std::stod(v[8]);
    r.pinned_s = std::stod(v[9]);
    out.push_back(r);
  }
  return int(out.size()) == trials;
}

std::string part_path(const std::string& dir, int k) { return dir + "/parts/" + part_name(k) + ".csv"; }

namespace {

void write_atomic(const std::string& path, const std::string& text) { io::write_text(path, text); }

// Records one experiment's trajectories and weights into memory; written when it finishes.
class Recorder final : public sim::ExperimentObserver {
 public:
  Recorder(const RunSpec& s, std::atomic<long>& trials_done) : spec_(s), trials_done_(trials_done) {}
  void trial_start(const sim::ExperimentSpec&, int trial, const double* W) override {
    if (spec_.record_weights && trial == 1) weights_.emplace_back(0, std::vector<double>(W, W + model::kSyn));
  }
  void trial_done(const sim::ExperimentSpec&, const sim::TrialRecord& r, const double* W) override {
    trials_done_.fetch_add(1);
    if (spec_.record_weights) weights_.emplace_back(r.trial, std::vector<double>(W, W + model::kSyn));
  }
  bool wants_poses() const override { return spec_.record_trajectory; }
  void pose(const sim::ExperimentSpec&, int trial, double t, const body::Pose& q, int reward) override {
    traj_ += std::to_string(trial);
    traj_ += ',';
    io::append_number(traj_, t);
    traj_ += ',';
    io::append_number(traj_, q.x);
    traj_ += ',';
    io::append_number(traj_, q.y);
    traj_ += ',';
    io::append_number(traj_, q.theta);
    traj_ += ',';
    traj_ += std::to_string(reward);
    traj_ += '\n';
  }
  void event(const sim::ExperimentSpec&, int trial, double t, const std::string& name) override {
    if (!spec_.record_trajectory) return;
    events_ += std::to_string(trial);
    events_ += ',';
    events_ += num(t);
    events_ += ',';
    events_ += name;
    events_ += '\n';
  }
  void write(const std::string& dir, int k) const {
    if (spec_.record_trajectory) {
      write_atomic(dir + "/trajectories/" + part_name(k) + ".csv", "trial,t,x,y,theta,reward\n" + traj_);
      write_atomic(dir + "/trajectories/" + part_name(k) + "_events.csv", "trial,t,event\n" + events_);
    }
    for (const auto& [n, W] : weights_) {
      char b[64];
      std::snprintf(b, sizeof b, "/weights/%s_trial_%02d.csv", part_name(k).c_str(), n);
      io::write_matrix(dir + b, W.data());
    }
  }

 private:
  const RunSpec& spec_;
  std::atomic<long>& trials_done_;
  std::string traj_ = "", events_;
  std::vector<std::pair<int, std::vector<double>>> weights_;
};

}  // namespace

std::string trials_header() {
  return "experiment,trial,time_to_goal_s,timed_out,wall_hits,random_walk_fraction,mean_action_magnitude,replays,robot_time_s,pinned_s";
}

std::string trial_line(const sim::TrialRecord& r) {
  return std::to_string(r.experiment) + "," + std::to_string(r.trial) + "," + num(r.time_to_goal) + "," +
         (r.timed_out ? "1" : "0") + "," + std::to_string(r.wall_hits) + "," + num(r.random_walk_fraction) + "," +
         num(r.mean_action_magnitude) + "," + std::to_string(r.replays) + "," + num(r.robot_time) + "," + num(r.pinned_s);
}

std::atomic<bool>& install_interrupt_handler() {
  struct sigaction sa {};
  sa.sa_handler = on_signal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, nullptr);
  sigaction(SIGTERM, &sa, nullptr);
  return g_stop;
}

int interrupt_signal() { return g_signal.load(); }

ItemsOutcome run_items(const std::vector<Item>& items, int threads, const std::atomic<bool>& stop, bool quiet,
                       const std::string& label) {
  const auto t0 = std::chrono::steady_clock::now();
  ItemsOutcome out;
  out.trials.assign(items.size(), {});
  out.done.assign(items.size(), false);
  for (const Item& it : items) {
    fs::create_directories(it.dir + "/parts");
    if (it.record_trajectory) fs::create_directories(it.dir + "/trajectories");
    if (it.record_weights) fs::create_directories(it.dir + "/weights");
  }
  std::atomic<std::size_t> next{0};
  std::atomic<long> trials_done{0};
  std::atomic<int> finished{0};
  std::mutex mu;
  std::condition_variable cv;
  std::atomic<bool> fatal_stop{false};
  auto worker = [&] {
    while (!stop.load() && !fatal_stop.load()) {
      const std::size_t i = next.fetch_add(1);
      if (i >= items.size()) break;
      const Item& it = items[i];
      RunSpec rs;  // what the recorder needs to know
      rs.record_trajectory = it.record_trajectory;
      rs.record_weights = it.record_weights;
      Recorder rec(rs, trials_done);
      try {
        sim::ExperimentResult r = sim::run_experiment(*it.params, it.spec, &rec, &stop);
        if (r.interrupted) break;
        std::string text = trials_header() + "\n";
        for (const auto& t : r.trials) text += trial_line(t) + "\n";
        rec.write(it.dir, it.spec.index);
        write_atomic(part_path(it.dir, it.spec.index), text);
        std::lock_guard<std::mutex> lock(mu);
        out.trials[i] = std::move(r.trials);
        out.done[i] = true;
        out.simulated_seconds += r.simulated_seconds;
      } catch (const NumericalError& e) {
        std::lock_guard<std::mutex> lock(mu);
        out.failures.push_back({int(i), e.what()});
      } catch (const std::exception& e) {
        // I/O (a full disk, a vanished directory): fatal for the whole run.
        std::lock_guard<std::mutex> lock(mu);
        if (out.fatal.empty()) out.fatal = e.what();
        fatal_stop.store(true);
      }
      finished.fetch_add(1);
      cv.notify_all();
    }
    cv.notify_all();
  };
  const int nthreads = std::max(1, std::min<int>(threads, int(items.size())));
  std::vector<std::thread> pool;
  for (int i = 0; i < nthreads; ++i) pool.emplace_back(worker);

  long total_trials = 0;
  for (const Item& it : items) total_trials += it.spec.trials;
  const bool tty = isatty(STDERR_FILENO);
  auto last = std::chrono::steady_clock::now();
  while (finished.load() < int(items.size()) && !stop.load() && !fatal_stop.load()) {
    {
      std::unique_lock<std::mutex> lock(mu);
      cv.wait_for(lock, std::chrono::milliseconds(250),
                  [&] { return finished.load() >= int(items.size()) || stop.load() || fatal_stop.load(); });
    }
    const auto now = std::chrono::steady_clock::now();
    if (quiet || now - last < std::chrono::seconds(tty ? 1 : 10)) continue;
    last = now;
    const double el = std::chrono::duration<double>(now - t0).count();
    const long td = trials_done.load();
    const double eta = td > 0 ? el * double(total_trials - td) / double(td) : 0;
    std::fprintf(stderr, "%s%s%d/%zu experiments, %ld/%ld trials, %.0f s elapsed, ETA %.0f s%s", tty ? "\r" : "",
                 label.c_str(), finished.load(), items.size(), td, total_trials, el, eta, tty ? "   " : "\n");
  }
  for (auto& th : pool) th.join();
  if (!quiet && tty) std::fprintf(stderr, "\n");
  if (!out.fatal.empty()) throw std::runtime_error(out.fatal);
  return out;
}

RunOutcome run_experiments(const RunSpec& spec, const std::atomic<bool>& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  RunOutcome out;
  const int n = spec.experiments;
  out.trials.assign(std::size_t(n), {});
  out.done.assign(std::size_t(n), false);
  std::vector<Item> items;
  for (int k = 0; k < n; ++k) {
    if (spec.resume && read_part(part_path(spec.out, k), spec.trials, out.trials[std::size_t(k)])) {
      out.done[std::size_t(k)] = true;
      ++out.completed;
      ++out.resumed;
      continue;
    }
    Item it;
    it.params = &spec.params;
    it.dir = spec.out;
    it.spec.index = k;
    it.spec.seed = spec.seed;
    it.spec.condition = spec.condition;
    it.spec.shared_condition = spec.condition;
    it.spec.trials = spec.trials;
    it.record_trajectory = spec.record_trajectory;
    it.record_weights = spec.record_weights;
    items.push_back(it);
  }
  fs::create_directories(spec.out + "/parts");
  const ItemsOutcome io = run_items(items, spec.threads, stop, spec.quiet, spec.label);
  for (std::size_t i = 0; i < items.size(); ++i) {
    const int k = items[i].spec.index;
    if (io.done[i]) {
      out.trials[std::size_t(k)] = io.trials[i];
      out.done[std::size_t(k)] = true;
      ++out.completed;
    }
  }
  for (const Failure& f : io.failures) out.failures.push_back({items[std::size_t(f.experiment)].spec.index, f.message});
  out.interrupted = stop.load() && out.completed + int(out.failures.size()) < n;
  out.simulated_seconds = io.simulated_seconds;
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void write_trials(const std::string& dir, const RunOutcome& o) {
  std::string text = trials_header() + "\n";
  for (std::size_t k = 0; k < o.trials.size(); ++k)
    if (o.done[k])
      for (const auto& t : o.trials[k]) text += trial_line(t) + "\n";
  write_atomic(dir + "/trials.csv", text);
  if (!o.failures.empty()) {
    std::string f = "experiment,message\n";
    for (const auto& e : o.failures) f += std::to_string(e.experiment) + "," + io::Json::quote(e.message) + "\n";
    write_atomic(dir + "/failures.csv", f);
  }
}

}  // namespace revreplay::experiment
