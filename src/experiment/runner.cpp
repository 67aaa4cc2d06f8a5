#include "experiment/runner.hpp"

#include <unistd.h>

#include <chrono>
#include <cstdlib>
#include <csignal>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <condition_variable>
#include <map>
#include <mutex>
#include <optional>
#include <system_error>
#include <thread>

#include "common/errors.hpp"
#include "io/csv.hpp"
#include "io/h5_describe.hpp"
#include "io/hdf5.hpp"
#include "io/integrity.hpp"
#include "io/manifest.hpp"
#include "model/network.hpp"
#include "sim/preflight.hpp"
#include "version.hpp"

namespace revreplay::experiment {
namespace fs = std::filesystem;

namespace {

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

Provenance run_provenance(const RunSpec& spec) {
  Items rec = {{"run.record_trajectory", spec.record_trajectory ? "true" : "false"},
               {"run.record_weights", spec.record_weights ? "true" : "false"},
               {"run.record_activity", spec.record_activity ? "true" : "false"}};
  if (spec.record_activity) {
    rec.emplace_back("run.activity_dt", num(spec.activity_dt));
    rec.emplace_back("run.activity_format", spec.activity_format == ActivityFormat::hdf5 ? "hdf5" : "csv");
  }
  return make_provenance(spec.params, spec.seed, spec.trials, spec.condition, spec.condition, rec);
}

void remove_stale(const std::string& dir, const std::vector<bool>& done) {
  std::error_code ec;
  for (const char* sub : {"parts", "trajectories", "weights", "activity"}) {
    const fs::path d = fs::path(dir) / sub;
    if (!fs::is_directory(d, ec)) continue;
    for (const auto& e : fs::directory_iterator(d, ec)) {
      const std::string name = e.path().filename().string();
      if (e.path().extension() == ".tmp") {
        fs::remove(e.path(), ec);
        continue;
      }
      if (std::string(sub) == "parts" || name.rfind("exp_", 0) != 0 || name.size() < 9) continue;
      const int k = std::atoi(name.substr(4, 5).c_str());
      if (k >= 0 && std::size_t(k) < done.size() && !done[std::size_t(k)]) fs::remove(e.path(), ec);
    }
  }
}

std::string part_path(const std::string& dir, int k) { return dir + "/parts/" + part_name(k) + ".csv"; }

std::vector<double> write_activity_cells(const std::string& dir, const model::Params& p) {
  fs::create_directories(dir);
  const model::Network net(p);
  std::vector<double> xy(2 * std::size_t(net.n_place()));
  std::string text = "cell,x,y\n";
  for (int j = 0; j < net.n_place(); ++j) {
    xy[std::size_t(2 * j)] = net.centre_x(j);
    xy[std::size_t(2 * j + 1)] = net.centre_y(j);
    text += std::to_string(j) + "," + num(xy[std::size_t(2 * j)]) + "," + num(xy[std::size_t(2 * j + 1)]) + "\n";
  }
  io::write_text(dir + "/cells.csv", text);
  return xy;
}

namespace {

void write_atomic(const std::string& path, const std::string& text) { io::write_text(path, text); }

// A testing hook: REVREPLAY_TEST_SIGNAL_AT=<event>:<trial>[:<experiment>] raises SIGINT when
// that experiment (default 0) reaches that event of that trial, so that tests deliver a real
// signal at a chosen phase: trial_start, wall (the manoeuvre), goal (the reward period), any
// engine event, or explore (half a second into the trial's exploration; needs
// --record-trajectory, since it is seen through the recorded poses).
void signal_hook(const sim::ExperimentSpec& e, int trial, const std::string& name) {
  static const char* at = std::getenv("REVREPLAY_TEST_SIGNAL_AT");
  if (at == nullptr) return;
  const std::string spec(at);
  const auto c1 = spec.find(':');
  if (c1 == std::string::npos || spec.substr(0, c1) != name) return;
  const auto c2 = spec.find(':', c1 + 1);
  const int want_trial = std::atoi(spec.substr(c1 + 1, c2 == std::string::npos ? std::string::npos : c2 - c1 - 1).c_str());
  const int want_exp = c2 == std::string::npos ? 0 : std::atoi(spec.substr(c2 + 1).c_str());
  if (trial == want_trial && e.index == want_exp) std::raise(SIGINT);
}

// Records one experiment's trajectories and weights into memory; written when it finishes.
class Recorder final : public sim::ExperimentObserver {
 public:
  Recorder(const Recording& s, const model::Params& p, std::atomic<long>& trials_done)
      : spec_(s), params_(p), n_place_(model::place_count(p)), n_syn_(model::synapse_count(p)), trials_done_(trials_done) {}
  void trial_start(const sim::ExperimentSpec& e, int trial, const double* W) override {
    signal_hook(e, trial, "trial_start");
    if (spec_.record_weights && trial == 1) weights_.emplace_back(0, std::vector<double>(W, W + n_syn_));
  }
  void trial_done(const sim::ExperimentSpec&, const sim::TrialRecord& r, const double* W) override {
    trials_done_.fetch_add(1);
    finished_.push_back(r);
    if (spec_.record_weights) weights_.emplace_back(r.trial, std::vector<double>(W, W + n_syn_));
  }
  bool wants_poses() const override { return spec_.record_trajectory; }
  double activity_interval() const override { return spec_.record_activity ? spec_.activity_dt : 0.0; }
  void activity(const sim::ExperimentSpec&, int trial, const sim::ActivitySample& a) override {
    if (spec_.activity_format == ActivityFormat::csv) {
      if (!act_csv_) act_csv_.emplace(act_base_ + ".csv", activity_header());
      std::string& l = act_line_;
      l = std::to_string(trial);
      for (double v : {a.t, a.pose.x, a.pose.y, a.pose.theta}) {
        l += ',';
        io::append_number(l, v);
      }
      l += ',';
      l += std::to_string(a.reward);
      for (double v : {a.action_angle, a.action_magnitude}) {
        l += ',';
        io::append_number(l, v);
      }
      for (int j = 0; j < n_place_; ++j) {
        l += ',';
        io::append_number(l, a.rates[j]);
      }
      act_csv_->line(l);
    } else {  // the doubles stream into growing datasets; the integers are written at the end
      io::H5File& f = activity_h5();
      act_trial_.push_back(trial);
      act_reward_.push_back(a.reward);
      const double pose[3] = {a.pose.x, a.pose.y, a.pose.theta}, action[2] = {a.action_angle, a.action_magnitude};
      f.append_rows("t", &a.t);
      f.append_rows("pose", pose);
      f.append_rows("action", action);
      f.append_rows("rates", a.rates);
    }
  }
  void pose(const sim::ExperimentSpec& e, int trial, double t, const body::Pose& q, int reward) override {
    if (reward == 0 && trial == explore_trial_ && ++explore_poses_ == 50) signal_hook(e, trial, "explore");
    if (trial != explore_trial_) explore_trial_ = trial, explore_poses_ = 0;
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
  void event(const sim::ExperimentSpec& e, int trial, double t, const std::string& name) override {
    signal_hook(e, trial, name);
    if (!spec_.record_trajectory && !spec_.record_activity) return;
    ev_trial_.push_back(trial);
    ev_t_.push_back(t);
    ev_name_.push_back(name);
  }
  // Where experiment `experiment`'s activity goes, and the cells' field centres (x, y pairs,
  // written to cells.csv by run_items), set before the experiment runs.
  void set_activity(const std::string& dir, int experiment, const std::vector<double>* cells) {
    act_base_ = dir + "/" + part_name(experiment);
    experiment_ = experiment;
    cells_ = cells;
  }
  const std::vector<sim::TrialRecord>& finished() const { return finished_; }
  void write(const std::string& dir, int k) {
    const std::string events = events_csv();
    if (spec_.record_activity) {
      if (spec_.activity_format == ActivityFormat::csv) {
        if (!act_csv_) act_csv_.emplace(act_base_ + ".csv", activity_header());
        act_csv_->commit();
        write_atomic(act_base_ + "_events.csv", events);
      } else {
        write_activity_h5();
      }
    }
    if (spec_.record_trajectory) {
      write_atomic(dir + "/trajectories/" + part_name(k) + ".csv", "trial,t,x,y,theta,reward\n" + traj_);
      write_atomic(dir + "/trajectories/" + part_name(k) + "_events.csv", events);
    }
    for (const auto& [n, W] : weights_) {
      char b[64];
      std::snprintf(b, sizeof b, "/weights/%s_trial_%02d.csv", part_name(k).c_str(), n);
      io::write_matrix(dir + b, W.data(), params_.action_count, n_place_);
    }
  }

 private:
  std::string activity_header() const {
    std::string h = "trial,t,x,y,theta,reward,action_angle,action_magnitude";
    for (int j = 0; j < n_place_; ++j) h += ",r" + std::to_string(j);
    return h;
  }
  std::string events_csv() const {
    std::string text = "trial,t,event\n";
    for (std::size_t i = 0; i < ev_t_.size(); ++i) text += std::to_string(ev_trial_[i]) + "," + num(ev_t_[i]) + "," + ev_name_[i] + "\n";
    return text;
  }
  // exp_<k>.h5(.tmp), opened with its growing datasets at the first sample (or at the end).
  io::H5File& activity_h5() {
    if (!act_h5_) {
      act_h5_ = std::make_unique<io::H5File>(act_base_ + ".h5");
      act_h5_->create_rows("t");
      act_h5_->create_rows("pose", 3);
      act_h5_->create_rows("action", 2);
      act_h5_->create_rows("rates", n_place_);
    }
    return *act_h5_;
  }
  void write_activity_h5();

  const Recording& spec_;
  const model::Params& params_;
  const int n_place_, n_syn_;  // the network's size
  std::atomic<long>& trials_done_;
  std::string act_base_, act_line_;
  int experiment_ = 0;
  const std::vector<double>* cells_ = nullptr;
  std::optional<io::CsvWriter> act_csv_;  // streamed to exp_<k>.csv.tmp; removed unless committed
  std::unique_ptr<io::H5File> act_h5_;     // streamed to exp_<k>.h5.tmp; removed unless committed
  std::vector<std::int32_t> act_trial_, act_reward_;
  std::vector<std::int32_t> ev_trial_;
  std::vector<double> ev_t_;
  std::vector<std::string> ev_name_;
  std::string traj_ = "";
  int explore_trial_ = 0, explore_poses_ = 0;
  std::vector<std::pair<int, std::vector<double>>> weights_;
  std::vector<sim::TrialRecord> finished_;
};

// /t [T], /trial [T], /pose [T, 3] (x, y, theta), /reward [T], /action [T, 2] (angle,
// magnitude), /rates [T, 100], /cells [100, 2] (field centres), /events/{trial,t,name}; the
// run's description (JSON: command line, build, preset, seed, activity_dt, config) as the root
// attribute "run", and version, git_revision, experiment (an integer) and activity_dt; every
// dataset's meaning, columns, units and codes (io/h5_describe.hpp).
void Recorder::write_activity_h5() {
  io::H5File& f = activity_h5();
  f.write("trial", act_trial_.data(), act_trial_.size());
  f.write("reward", act_reward_.data(), act_reward_.size());
  f.write("cells", cells_->data(), std::size_t(n_place_), 2);
  f.write("events/trial", ev_trial_.data(), ev_trial_.size());
  f.write("events/t", ev_t_.data(), ev_t_.size());
  f.write_strings("events/name", ev_name_);
  f.attr("run", spec_.activity_attrs);
  f.attr("version", kVersion);
  f.attr("git_revision", kGitRevision);
  f.attr("/", "activity_dt", spec_.activity_dt);
  f.attr_int("/", "experiment", experiment_);
  io::describe_activity_h5(f, params_);
  f.commit();
}

}  // namespace


namespace {

struct Pool {
  std::vector<Failure> failures;  // experiment = the job's index
  std::exception_ptr fatal;       // the first other exception
  std::string fatal_message;
};

// The workers of every run: job(i) for i = 0 .. n-1 on min(threads, n) threads (each takes the
// next i when it is free) until every job is done, `stop` is set, or a job fails. A NumericalError
// fails only its job (recorded); any other exception (I/O, ...) is fatal: no job starts after it,
// and the first is kept. A job returns false when it was interrupted (its thread stops). The
// calling thread waits, calling tick() every `interval` (and once at the end).
Pool run_pool(std::size_t n, int threads, const std::atomic<bool>& stop, const std::function<bool(std::size_t)>& job,
              std::chrono::milliseconds interval, const std::function<void(int finished)>& tick) {
  Pool out;
  std::atomic<std::size_t> next{0};
  std::atomic<int> finished{0};
  std::atomic<bool> fatal_stop{false};
  std::mutex mu;
  std::condition_variable cv;
  auto worker = [&] {
    while (!stop.load() && !fatal_stop.load()) {
      const std::size_t i = next.fetch_add(1);
      if (i >= n) break;
      try {
        if (!job(i)) break;
      } catch (const NumericalError& e) {
        std::lock_guard<std::mutex> lock(mu);
        out.failures.push_back({int(i), e.what()});
      } catch (const std::exception& e) {
        std::lock_guard<std::mutex> lock(mu);
        if (!out.fatal) out.fatal = std::current_exception(), out.fatal_message = e.what();
        fatal_stop.store(true);
      }
      finished.fetch_add(1);
      cv.notify_all();
    }
    cv.notify_all();
  };
  const int nthreads = std::max(1, std::min<int>(threads, int(n)));
  std::vector<std::thread> pool;
  try {
    for (int i = 0; i < nthreads; ++i) pool.emplace_back(worker);
  } catch (const std::system_error& e) {
    // (A memory or process limit.) The workers already started are stopped and joined: a
    // std::thread destroyed while joinable would abort the process with the lock held.
    fatal_stop.store(true);
    cv.notify_all();
    for (auto& th : pool) th.join();
    throw std::runtime_error("cannot start worker thread " + std::to_string(pool.size() + 1) + " of " +
                             std::to_string(nthreads) + " (" + e.what() + "); fewer --threads, or a higher memory limit");
  }
  const auto busy = [&] { return finished.load() < int(n) && !stop.load() && !fatal_stop.load(); };
  while (busy()) {
    {
      std::unique_lock<std::mutex> lock(mu);
      cv.wait_for(lock, interval, [&] { return !busy(); });
    }
    tick(finished.load());
  }
  for (auto& th : pool) th.join();
  return out;
}

sim::ExperimentSpec experiment_spec(const Experiments& e, int k) {
  sim::ExperimentSpec s;  // condition c, and the same stream for the weights and start poses
  s.index = k;
  s.seed = e.seed;
  s.condition = e.condition;
  s.shared_condition = e.condition;
  s.trials = e.trials;
  return s;
}

}  // namespace

ItemsOutcome run_items(const std::vector<Item>& items, int threads, const std::atomic<bool>& stop, bool quiet,
                       const std::string& label) {
  const auto t0 = std::chrono::steady_clock::now();
  ItemsOutcome out;
  out.trials.assign(items.size(), {});
  out.done.assign(items.size(), false);
  std::map<std::string, std::vector<double>> cells;  // activity: field centres per directory
  for (const Item& it : items) {
    fs::create_directories(it.dir + "/parts");
    if (it.record_trajectory) fs::create_directories(it.dir + "/trajectories");
    if (it.record_weights) fs::create_directories(it.dir + "/weights");
    if (it.record_activity && !cells.count(it.dir)) cells[it.dir] = write_activity_cells(it.dir + "/activity", *it.params);
  }
  std::atomic<long> trials_done{0};
  std::mutex mu;
  const auto job = [&](std::size_t i) {
    const Item& it = items[i];
    Recorder rec(it, *it.params, trials_done);
    rec.set_activity(it.dir + "/activity", it.spec.index, it.record_activity ? &cells.at(it.dir) : nullptr);
    sim::ExperimentResult r = sim::run_experiment(*it.params, it.spec, &rec, &stop);
    if (r.interrupted) {
      std::lock_guard<std::mutex> lock(mu);
      out.partial.insert(out.partial.end(), rec.finished().begin(), rec.finished().end());
      return false;
    }
    std::string text = part_provenance_line(it.digest) + "\n" + trials_header() + "\n";
    for (const auto& t : r.trials) text += trial_line(t) + "\n";
    rec.write(it.dir, it.spec.index);
    write_atomic(part_path(it.dir, it.spec.index), text);
    std::lock_guard<std::mutex> lock(mu);
    out.trials[i] = std::move(r.trials);
    out.done[i] = true;
    out.simulated_seconds += r.simulated_seconds;
    return true;
  };
  long total_trials = 0;
  for (const Item& it : items) total_trials += it.spec.trials;
  const bool tty = isatty(STDERR_FILENO);
  auto last = std::chrono::steady_clock::now();
  const auto progress = [&](int finished) {
    const auto now = std::chrono::steady_clock::now();
    if (quiet || now - last < std::chrono::seconds(tty ? 1 : 10)) return;
    last = now;
    const double el = std::chrono::duration<double>(now - t0).count();
    const long td = trials_done.load();
    const double eta = td > 0 ? el * double(total_trials - td) / double(td) : 0;
    std::fprintf(stderr, "%s%s%d/%zu experiments, %ld/%ld trials, %.0f s elapsed, ETA %.0f s%s", tty ? "\r" : "",
                 label.c_str(), finished, items.size(), td, total_trials, el, eta, tty ? "   " : "\n");
  };
  // I/O (a full disk, a vanished directory) is fatal for the whole run.
  Pool pool = run_pool(items.size(), threads, stop, job, std::chrono::milliseconds(250), progress);
  if (!quiet && tty) std::fprintf(stderr, "\n");
  if (pool.fatal) throw std::runtime_error(pool.fatal_message);
  out.failures = std::move(pool.failures);
  return out;
}

RunOutcome run_experiments(const RunSpec& spec, const std::atomic<bool>& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  RunOutcome out;
  const int n = spec.experiments;
  out.trials.assign(std::size_t(n), {});
  out.done.assign(std::size_t(n), false);
  std::vector<Item> items;
  const Provenance prov = run_provenance(spec);
  const std::string digest = prov.digest;
  if (spec.resume) check_provenance(spec.out, {{"run", prov}}, "--resume");
  for (int k = 0; k < n; ++k) {
    if (spec.resume && read_part(part_path(spec.out, k), k, spec.trials, digest, out.trials[std::size_t(k)], spec.params.timeout)) {
      out.done[std::size_t(k)] = true;
      ++out.completed;
      ++out.resumed;
      continue;
    }
    Item it;
    static_cast<Recording&>(it) = spec;
    it.params = &spec.params;
    it.dir = spec.out;
    it.spec = experiment_spec(spec, k);
    it.spec.robot = spec.robot;
    it.digest = digest;
    items.push_back(it);
  }
  // Everything on disk belongs to this configuration: from here on the directory is written.
  write_provenance(spec.out, {{"run", prov}});
  fs::create_directories(spec.out + "/parts");
  remove_stale(spec.out, out.done);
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
  out.partial = io.partial;
  out.interrupted = stop.load();  // a stop request at any moment is reported (exit 128 + signal)
  out.simulated_seconds = io.simulated_seconds;
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

RunOutcome run_in_memory(const Experiments& e, const std::function<sim::ExperimentObserver*(int)>& observer,
                         const std::function<bool(int)>& poll) {
  sim::preflight(e.params);  // the body, the start pose and the goal's reach, before any work
  const auto t0 = std::chrono::steady_clock::now();
  RunOutcome out;
  const std::size_t n = std::size_t(std::max(0, e.experiments));
  out.trials.assign(n, {});
  out.done.assign(n, false);
  std::atomic<bool> stop{false};
  std::mutex mu;
  const auto job = [&](std::size_t k) {
    sim::ExperimentResult r = sim::run_experiment(e.params, experiment_spec(e, int(k)), observer ? observer(int(k)) : nullptr, &stop);
    if (r.interrupted) return false;
    std::lock_guard<std::mutex> lock(mu);
    out.trials[k] = std::move(r.trials);
    out.done[k] = true;
    ++out.completed;
    out.simulated_seconds += r.simulated_seconds;
    return true;
  };
  const auto tick = [&](int finished) {
    if (poll && !poll(finished)) stop.store(true);
  };
  Pool pool = run_pool(n, e.threads, stop, job, std::chrono::milliseconds(50), tick);
  out.interrupted = stop.load();
  if (pool.fatal && !out.interrupted) std::rethrow_exception(pool.fatal);
  out.failures = std::move(pool.failures);
  out.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

void write_trials(io::PendingFiles& files, const std::string& dir, const RunOutcome& o) {
  std::string text = trials_header() + "\n";
  for (std::size_t k = 0; k < o.trials.size(); ++k)
    if (o.done[k])
      for (const auto& t : o.trials[k]) text += trial_line(t) + "\n";
  files.write(dir + "/trials.csv", text);
  if (!o.failures.empty()) {
    std::string f = "experiment,message\n";
    for (const auto& e : o.failures) f += std::to_string(e.experiment) + "," + io::Json::quote(e.message) + "\n";
    files.write(dir + "/failures.csv", f);
  }
}

}  // namespace revreplay::experiment
