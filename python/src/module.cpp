// revreplay._core: the C++ core as a Python extension (pybind11). A thin layer: it resolves
// parameters exactly as the command line does, runs the same functions, and hands back numpy
// arrays. The Python package (python/revreplay/__init__.py) adds pandas, docstrings and the
// Gymnasium-style MazeEnv wrapper.
//
// Long calls release the GIL and poll Python's signal handlers every 50 ms, so Ctrl-C in a
// notebook stops the experiments cleanly (KeyboardInterrupt; nothing half-finished is returned).
#include <pybind11/numpy.h>
#include <pybind11/pybind11.h>
#include <pybind11/stl.h>

#include <algorithm>
#include <cctype>
#include <atomic>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <exception>
#include <iterator>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "common/errors.hpp"
#include "common/number.hpp"
#include "common/threads.hpp"
#include "experiment/arguments.hpp"
#include "experiment/runner.hpp"
#include "experiment/trials.hpp"
#include "io/config.hpp"
#include "io/csv.hpp"
#include "io/manifest.hpp"
#include "model/network.hpp"
#include "model/params.hpp"
#include "sim/closed_loop.hpp"
#include "sim/trace.hpp"
#include "version.hpp"

namespace py = pybind11;
using namespace revreplay;
using model::kAction;
using model::kPlace;
using model::kSyn;

namespace {

// Parameters from a preset and "key=value" overrides, with the command line's messages.
model::Params resolve(const std::string& preset, const std::vector<std::string>& overrides) {
  return io::resolve(preset, overrides).params;
}

std::string params_json(const std::string& preset, const std::vector<std::string>& overrides) {
  return io::params_json(resolve(preset, overrides));
}

// An integer argument (a Python int of any size), InputError unless it is in the range (with
// the range's own message, so a huge value is refused, not wrapped around).
const py::int_& in_range(const py::int_& v, const experiment::IntRange& r) {
  if (v < py::int_(r.lo) || v > py::int_(r.hi))
    throw InputError(experiment::out_of_range(r, py::str(py::handle(v)).cast<std::string>(), r.name));
  return v;
}

// Releases the GIL while `busy()` is true, polling Python's signal handlers; on a pending
// signal sets `stop` and returns false (the Python error stays set for the caller).
template <class Busy>
bool wait_interruptibly(Busy busy, std::atomic<bool>& stop, std::mutex& m, std::condition_variable& cv) {
  bool ok = true;
  py::gil_scoped_release release;
  std::unique_lock<std::mutex> lock(m);
  while (busy()) {
    cv.wait_for(lock, std::chrono::milliseconds(50));
    if (!busy()) break;
    lock.unlock();
    {
      py::gil_scoped_acquire acquire;
      if (PyErr_CheckSignals() != 0) ok = false;
    }
    lock.lock();
    if (!ok) {
      stop.store(true);
      cv.notify_all();
      break;
    }
  }
  return ok;
}

template <class T>
py::array_t<T> array2(const std::vector<T>& v, std::size_t rows, std::size_t cols) {
  py::array_t<T> a({rows, cols});
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}
template <class T>
py::array_t<T> array1(const std::vector<T>& v) {
  py::array_t<T> a(v.size());
  std::copy(v.begin(), v.end(), a.mutable_data());
  return a;
}
// W column-major (72 x 100 as stored) -> a (72, 100) row-major array, as weights CSVs are laid out.
py::array_t<double> weights_array(const double* W) {
  py::array_t<double> a({std::size_t(kAction), std::size_t(kPlace)});
  double* d = a.mutable_data();
  for (int i = 0; i < kAction; ++i)
    for (int j = 0; j < kPlace; ++j) d[std::size_t(i) * kPlace + j] = W[std::size_t(j) * kAction + i];
  return a;
}

// ---- trace -----------------------------------------------------------------------------------

struct Collect final : sim::TraceSink {
  std::vector<double> t, rates, currents, psi, D, F, place, ymean, y;
  std::vector<double> ev_t;
  std::vector<std::string> ev_name;
  std::vector<std::tuple<double, std::vector<double>, std::vector<double>>> snaps;
  static void put(std::vector<double>& v, const double* p, int n, double tt, const char* what) {
    for (int i = 0; i < n; ++i)
      if (!std::isfinite(p[i]))
        throw NumericalError("non-finite value at t = " + number_fixed(tt) + " s: " + what + "_" + std::to_string(i));
    v.insert(v.end(), p, p + n);
  }
  void sample(const sim::TraceSample& s) override {
    put(rates, s.x, kPlace, s.t, "rate");
    put(currents, s.I, kPlace, s.t, "I");
    put(psi, s.psi, kPlace, s.t, "psi");
    put(D, s.D, kPlace, s.t, "D");
    put(F, s.F, kPlace, s.t, "F");
    put(place, s.place_input, kPlace, s.t, "I_place");
    put(ymean, s.ytilde, kAction, s.t, "ytilde");
    put(y, s.y, kAction, s.t, "y");
    t.push_back(s.t);
  }
  void event(double tt, const std::string& name) override {
    ev_t.push_back(tt);
    ev_name.push_back(name);
  }
  void snapshot(std::size_t, double tt, const double* W, const double* e) override {
    snaps.emplace_back(tt, std::vector<double>(W, W + kSyn), std::vector<double>(e, e + kSyn));
  }
};

// The trajectory array as the CSV text `trace` reads, so it is checked by the same parser
// (messages name "trajectory array" and the CSV line: row k of the array is line k + 2).
std::string trajectory_text(const py::array_t<double, py::array::c_style | py::array::forcecast>& a) {
  if (a.ndim() != 2 || a.shape(1) != 5)
    throw InputError("trajectory: expected an array of shape (n, 5) with columns t, x, y, theta, reward; got " +
                     std::to_string(a.ndim()) + " dimension(s)" + (a.ndim() == 2 ? " and " + std::to_string(a.shape(1)) + " columns" : ""));
  std::string text = "t,x,y,theta,reward\n";
  const double* d = a.data();
  for (py::ssize_t r = 0; r < a.shape(0); ++r) {
    for (int c = 0; c < 5; ++c) {
      if (c) text += ',';
      const double v = d[r * 5 + c];
      if (c == 4 && std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e9) text += std::to_string(long(v));
      else io::append_number(text, v);
    }
    text += '\n';
  }
  return text;
}

py::dict trace(const std::string& preset, const std::vector<std::string>& overrides,
               const py::array_t<double, py::array::c_style | py::array::forcecast>& trajectory, const py::object& weights,
               const py::int_& seed_arg, double sample_dt, const std::vector<double>& snapshot_at) {
  const model::Params p = resolve(preset, overrides);
  const std::uint64_t seed = in_range(seed_arg, experiment::kSeedRange).cast<std::uint64_t>();
  const std::vector<sim::TrajectoryRow> rows = [&] {
    try {
      return io::parse_trajectory(trajectory_text(trajectory), "trajectory array");
    } catch (const InputError& e) {  // "trajectory array:<line>: ..." -> the array's row
      const std::string m = e.what(), head = "trajectory array:";
      if (m.rfind(head, 0) == 0) {
        std::size_t end = head.size();
        while (end < m.size() && std::isdigit(static_cast<unsigned char>(m[end]))) ++end;
        long long line = 0;
        if (end > head.size() && end < m.size() && m[end] == ':' &&
            parse_integer(std::string_view(m).substr(head.size(), end - head.size()), line)) {
          throw InputError("trajectory row " + std::to_string(line - 2) + " (CSV line " + std::to_string(line) + ")" +
                           m.substr(end));
        }
      }
      throw;
    }
  }();
  const model::Network net(p);
  std::vector<double> W0;
  if (weights.is_none()) {
    W0 = sim::random_weights(net, seed);
  } else {
    const auto w = weights.cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
    if (w.ndim() != 2 || w.shape(0) != kAction || w.shape(1) != kPlace)
      throw InputError("weights: expected an array of shape (72, 100) (action cells x place cells)");
    std::string text;
    for (int i = 0; i < kAction; ++i) {
      for (int j = 0; j < kPlace; ++j) {
        if (j) text += ',';
        io::append_number(text, w.data()[i * kPlace + j]);
      }
      text += '\n';
    }
    W0 = io::parse_weights(text, "weights array");
  }
  if (!(sample_dt > 0) || !std::isfinite(sample_dt)) throw InputError("sample_dt " + number_fixed(sample_dt) + " must be > 0");
  for (std::size_t k = 0; k < snapshot_at.size(); ++k) {
    if (!std::isfinite(snapshot_at[k]) || snapshot_at[k] < rows.front().t)
      throw InputError("snapshot_at " + number_fixed(snapshot_at[k]) + " is before the first sample or not finite");
    for (std::size_t j = 0; j < k; ++j)
      if (snapshot_at[j] == snapshot_at[k]) throw InputError("snapshot_at " + number_fixed(snapshot_at[k]) + " is given twice");
  }
  sim::TraceSpec spec;
  spec.seed = seed;
  spec.sample_dt = sample_dt;
  spec.snapshot_times = snapshot_at;
  std::atomic<bool> stop{false};
  spec.stop = &stop;
  Collect sink;
  sim::TraceResult res;
  std::exception_ptr err;
  std::atomic<bool> running{true};
  std::mutex m;
  std::condition_variable cv;
  std::thread worker([&] {
    try {
      res = sim::run_trace(net, rows, W0.data(), spec, sink);
    } catch (...) {
      err = std::current_exception();
    }
    std::lock_guard<std::mutex> lock(m);
    running.store(false);
    cv.notify_all();
  });
  const bool ok = wait_interruptibly([&] { return running.load(); }, stop, m, cv);
  worker.join();
  if (!ok) throw py::error_already_set();
  if (err) std::rethrow_exception(err);
  const std::size_t T = sink.t.size();
  py::dict out;
  out["t"] = array1(sink.t);
  out["rates"] = array2(sink.rates, T, kPlace);
  out["currents"] = array2(sink.currents, T, kPlace);
  out["psi"] = array2(sink.psi, T, kPlace);
  out["stp_d"] = array2(sink.D, T, kPlace);
  out["stp_f"] = array2(sink.F, T, kPlace);
  out["place_input"] = array2(sink.place, T, kPlace);
  out["action_mean"] = array2(sink.ymean, T, kAction);
  out["action"] = array2(sink.y, T, kAction);
  out["weights_final"] = weights_array(res.W_final.data());
  out["elig_final"] = weights_array(res.e_final.data());
  out["event_t"] = array1(sink.ev_t);
  out["event_name"] = sink.ev_name;
  py::list snaps;
  for (const auto& [tt, W, e] : sink.snaps) snaps.append(py::make_tuple(tt, weights_array(W.data()), weights_array(e.data())));
  out["snapshots"] = snaps;
  py::dict stats;
  stats["integrator"] = res.integrator;
  stats["steps"] = res.stats.steps;
  stats["rhs_evals"] = res.stats.rhs_evals;
  stats["resets"] = res.stats.resets;
  stats["pose_jumps"] = res.pose_jumps;
  out["stats"] = stats;
  return out;
}

// ---- run -------------------------------------------------------------------------------------

// A trial record as a dict {column: value} with trials.csv's columns (experiment/trials.hpp).
py::dict trial_dict(const sim::TrialRecord& r) {
  py::dict d;
  for (const experiment::TrialColumn& c : experiment::trial_columns()) {
    const double v = c.get(r);
    if (c.kind == experiment::ColumnKind::real) d[c.name] = v;
    else d[c.name] = std::int64_t(v);
  }
  return d;
}

struct ActivityRecorder final : sim::ExperimentObserver {
  double dt = 0;
  std::vector<std::int32_t> trial, reward, ev_trial;
  std::vector<double> t, pose, action, rates, ev_t;
  std::vector<std::string> ev_name;
  double activity_interval() const override { return dt; }
  void activity(const sim::ExperimentSpec&, int tr, const sim::ActivitySample& a) override {
    trial.push_back(tr);
    t.push_back(a.t);
    pose.insert(pose.end(), {a.pose.x, a.pose.y, a.pose.theta});
    reward.push_back(a.reward);
    action.insert(action.end(), {a.action_angle, a.action_magnitude});
    rates.insert(rates.end(), a.rates, a.rates + kPlace);
  }
  void event(const sim::ExperimentSpec&, int tr, double tt, const std::string& name) override {
    if (!(dt > 0)) return;
    ev_trial.push_back(tr);
    ev_t.push_back(tt);
    ev_name.push_back(name);
  }
  py::dict arrays() const {
    py::dict d;
    d["trial"] = array1(trial);
    d["t"] = array1(t);
    d["pose"] = array2(pose, t.size(), 3);
    d["reward"] = array1(reward);
    d["action"] = array2(action, t.size(), 2);
    d["rates"] = array2(rates, t.size(), kPlace);
    d["event_trial"] = array1(ev_trial);
    d["event_t"] = array1(ev_t);
    d["event_name"] = ev_name;
    return d;
  }
};

py::dict run(const std::string& preset, const std::vector<std::string>& overrides, const py::int_& trials,
             const py::int_& experiments, const py::int_& seed, const py::int_& threads, bool record_activity,
             double activity_dt) {
  experiment::Experiments e;  // as `revreplay run` builds them: condition 0
  e.params = resolve(preset, overrides);
  e.trials = in_range(trials, experiment::kTrialsRange).cast<int>();
  e.experiments = in_range(experiments, experiment::kExperimentsRange).cast<int>();
  e.seed = in_range(seed, experiment::kSeedRange).cast<std::uint64_t>();
  e.threads = in_range(threads, experiment::kThreadsRange).cast<int>();
  if (record_activity) experiment::check(experiment::kActivityDtRange, activity_dt, "activity_dt");
  const std::size_t n = std::size_t(e.experiments);
  std::vector<ActivityRecorder> recorders(record_activity ? n : 0);
  std::function<sim::ExperimentObserver*(int)> observer;
  if (record_activity) {
    for (ActivityRecorder& r : recorders) r.dt = activity_dt;
    observer = [&](int k) { return &recorders[std::size_t(k)]; };
  }
  experiment::RunOutcome o;
  {
    // The experiment runner's workers, as the command line's; this thread checks for Ctrl-C.
    py::gil_scoped_release release;
    o = experiment::run_in_memory(e, observer, [] {
      py::gil_scoped_acquire acquire;
      return PyErr_CheckSignals() == 0;
    });
  }
  if (o.interrupted) throw py::error_already_set();
  const auto& columns = experiment::trial_columns();
  std::vector<std::vector<double>> values(columns.size());
  std::vector<std::string> failures(n);
  for (const experiment::Failure& f : o.failures) failures[std::size_t(f.experiment)] = f.message;
  py::list failed, activity;
  for (std::size_t k = 0; k < n; ++k) {
    if (!failures[k].empty()) failed.append(py::make_tuple(int(k), failures[k]));
    for (const auto& r : o.trials[k])
      for (std::size_t c = 0; c < values.size(); ++c) values[c].push_back(columns[c].get(r));
    if (record_activity) activity.append(failures[k].empty() ? recorders[k].arrays() : py::dict());
  }
  py::dict cols;  // the columns of trials.csv, in its order (integers as int64, as pandas reads them)
  for (std::size_t c = 0; c < values.size(); ++c) {
    if (columns[c].kind == experiment::ColumnKind::real) cols[columns[c].name] = array1(values[c]);
    else cols[columns[c].name] = array1(std::vector<std::int64_t>(values[c].begin(), values[c].end()));
  }
  py::dict out;
  out["columns"] = cols;
  out["failures"] = failed;
  out["activity"] = activity;
  out["config"] = io::params_json(e.params);
  return out;
}

// ---- an environment for outside agents ----------------------------------------------------------

// The closed loop runs on a worker thread; at every decision it hands the decision point to the
// Python side and waits for a heading; at the end of a trial it waits to be told to go on.
class Env final : public sim::ExperimentObserver {
 public:
  Env(model::Params p, std::uint64_t seed) : p_(std::move(p)), seed_(seed) {}
  ~Env() override { shutdown(); }

  // Starts experiment `seed` (new random weights) or, without a seed, the next trial of the
  // current one. Returns the first decision point (or the trial's end).
  py::dict reset(const std::optional<py::int_>& seed_arg) {
    std::optional<std::uint64_t> seed;
    if (seed_arg) seed = in_range(*seed_arg, experiment::kSeedRange).cast<std::uint64_t>();
    const State st = state();
    if (seed || !worker_.joinable() || st == State::finished) {
      shutdown();
      if (seed) seed_ = *seed;
      start();
    } else if (st == State::trial_over) {
      std::lock_guard<std::mutex> lock(m_);
      proceed_ = true;
      cv_.notify_all();
    } else {
      throw InputError("reset() without a seed continues with the next trial, but this trial is not over: step() until "
                       "terminated or truncated, or reset(seed=...) to start a new experiment");
    }
    return wait_post();
  }

  py::dict step(double heading) {
    if (!worker_.joinable()) throw InputError("step() before reset()");
    const State st = state();
    if (st == State::trial_over || st == State::finished)
      throw InputError("the trial is over (terminated or truncated): call reset() for the next trial");
    if (!std::isfinite(heading)) throw InputError("heading " + number_fixed(heading) + " must be a finite angle (rad)");
    {
      std::lock_guard<std::mutex> lock(m_);
      action_ = heading;
      have_action_ = true;
      cv_.notify_all();
    }
    return wait_post();
  }

  void close() { shutdown(); }

  // ---- observer (worker thread)
  bool wants_decisions() const override { return true; }
  bool wants_poses() const override { return true; }
  void pose(const sim::ExperimentSpec&, int, double t, const body::Pose& q, int) override {
    last_pose_ = q;
    last_t_ = t;
  }
  void event(const sim::ExperimentSpec&, int, double, const std::string& name) override {
    if (name == "goal") reached_goal_ = true;
  }
  double decide(const sim::ExperimentSpec&, int trial, const sim::DecisionPoint& d) override {
    std::unique_lock<std::mutex> lock(m_);
    dp_ = d;
    std::copy(d.rates, d.rates + kPlace, rates_.begin());
    trial_ = trial;
    last_pose_ = d.pose;
    last_t_ = d.t;
    post(State::at_decision);
    cv_.wait(lock, [&] { return have_action_ || stop_.load(); });
    have_action_ = false;
    state_ = State::running;
    return stop_.load() ? std::numeric_limits<double>::quiet_NaN() : action_;
  }
  void trial_done(const sim::ExperimentSpec&, const sim::TrialRecord& r, const double*) override {
    std::unique_lock<std::mutex> lock(m_);
    record_ = r;
    trial_ = r.trial;
    post(State::trial_over);
    cv_.wait(lock, [&] { return proceed_ || stop_.load(); });
    proceed_ = false;
    reached_goal_ = false;
    state_ = State::running;
  }

 private:
  enum class State { running, at_decision, trial_over, finished };

  State state() {
    std::lock_guard<std::mutex> lock(m_);
    return state_;
  }

  void post(State s) {  // (m_ held)
    state_ = s;
    ++seq_;
    cv_.notify_all();
  }

  void start() {
    stop_.store(false);
    state_ = State::running;
    have_action_ = proceed_ = reached_goal_ = false;
    error_ = nullptr;
    {
      std::lock_guard<std::mutex> lock(m_);
      seq_seen_ = seq_;  // what the previous worker posted on its way out is not news
    }
    worker_ = std::thread([this] {
      sim::ExperimentSpec spec;
      spec.seed = seed_;
      spec.trials = 1000000;
      try {
        sim::run_experiment(p_, spec, this, &stop_);
      } catch (...) {
        error_ = std::current_exception();
      }
      std::lock_guard<std::mutex> lock(m_);
      post(State::finished);
    });
  }

  void shutdown() {
    if (!worker_.joinable()) return;
    {
      std::lock_guard<std::mutex> lock(m_);
      stop_.store(true);
      cv_.notify_all();
    }
    {
      py::gil_scoped_release release;
      worker_.join();
    }
  }

  // Waits for the worker's next decision point or trial end; what it posted, as a dict.
  py::dict wait_post() {
    const long seen = seq_seen_;
    const bool ok = wait_interruptibly([&] { return seq_ == seen; }, stop_, m_, cv_);
    if (!ok) {
      shutdown();
      throw py::error_already_set();
    }
    std::lock_guard<std::mutex> lock(m_);
    seq_seen_ = seq_;
    if (state_ == State::finished && error_) {
      std::exception_ptr e = error_;
      error_ = nullptr;
      std::rethrow_exception(e);
    }
    py::dict d;
    d["trial"] = trial_;
    if (state_ == State::at_decision) {
      d["kind"] = "decision";
      d["t"] = dp_.t;
      d["explore_time"] = dp_.explore_time;
      d["pose"] = py::make_tuple(dp_.pose.x, dp_.pose.y, dp_.pose.theta);
      py::array_t<double> r(kPlace);
      std::copy(rates_.begin(), rates_.end(), r.mutable_data());
      d["rates"] = r;
      d["network_heading"] = dp_.network_target;
      d["network_magnitude"] = dp_.network_magnitude;
      d["network_random_walk"] = dp_.random_walk;
    } else {
      d["kind"] = state_ == State::trial_over ? "trial_over" : "finished";
      d["t"] = last_t_;
      d["pose"] = py::make_tuple(last_pose_.x, last_pose_.y, last_pose_.theta);
      py::array_t<double> r(kPlace);
      std::copy(rates_.begin(), rates_.end(), r.mutable_data());
      d["rates"] = r;
      d["trial_record"] = trial_dict(record_);
      d["reached_goal"] = reached_goal_;
    }
    return d;
  }

  const model::Params p_;
  std::uint64_t seed_;
  std::thread worker_;
  std::atomic<bool> stop_{false};
  std::mutex m_;
  std::condition_variable cv_;
  State state_ = State::running;
  long seq_ = 0, seq_seen_ = 0;
  bool have_action_ = false, proceed_ = false, reached_goal_ = false;
  double action_ = 0;
  sim::DecisionPoint dp_;
  std::array<double, kPlace> rates_{};
  body::Pose last_pose_;
  double last_t_ = 0;
  int trial_ = 0;
  sim::TrialRecord record_;
  std::exception_ptr error_;
};

}  // namespace

PYBIND11_MODULE(_core, m) {
  m.doc() = "revreplay's C++ core (see the revreplay package for the documented API)";
  static py::exception<NumericalError> numerical(m, "NumericalError", PyExc_ArithmeticError);
  py::register_exception_translator([](std::exception_ptr p) {
    try {
      if (p) std::rethrow_exception(p);
    } catch (const InputError& e) {
      PyErr_SetString(PyExc_ValueError, e.what());
    } catch (const NumericalError& e) {
      PyErr_SetString(numerical.ptr(), e.what());
    }
  });
  m.attr("__version__") = kVersion;
  m.attr("git_revision") = kGitRevision;
  m.attr("n_place") = kPlace;
  m.attr("n_action") = kAction;
  m.def("params_json", &params_json, py::arg("preset"), py::arg("overrides"));
  // The tables the Python layer checks its arguments with (the command line reads the same).
  m.def("shortcuts", [] {
    py::dict d;  // keyword -> parameter key, in the command line's order (tau-e -> tau_e)
    auto add = [&](const experiment::Shortcut& s) {
      std::string kw = s.option;
      std::replace(kw.begin(), kw.end(), '-', '_');
      d[py::str(kw)] = s.key;
    };
    for (const experiment::Shortcut& s : experiment::kShortcuts) add(s);
    add(experiment::kBodyShortcut);
    return d;
  });
  m.def("limits", [] {
    py::dict d;  // name -> (lo, hi), inclusive
    for (const experiment::IntRange& r : experiment::kIntRanges) d[r.name] = py::make_tuple(py::int_(r.lo), py::int_(r.hi));
    d[experiment::kActivityDtRange.name] = py::make_tuple(experiment::kActivityDtRange.lo, experiment::kActivityDtRange.hi);
    return d;
  });
  m.def("param_kinds", [] {
    py::dict d;  // parameter key -> "real" | "integer" | "boolean" | "choice"
    for (const model::ParamSpec& s : model::param_table()) {
      const char* k = s.kind == model::Kind::real      ? "real"
                      : s.kind == model::Kind::integer ? "integer"
                      : s.kind == model::Kind::boolean ? "boolean"
                                                       : "choice";
      d[py::str(s.key)] = k;
    }
    return d;
  });
  m.def("param_key", [](const std::string& spelling) -> py::object {
    const model::ParamSpec* s = model::find_param(io::trim_copy(spelling));  // as io::apply_override reads it
    return s ? py::object(py::str(s->key)) : py::object(py::none());
  }, "the parameter key a spelling of it means (None if it names none)");
  m.def("trial_columns", [] {
    py::list l;  // (name, "integer" | "flag" | "real") in trials.csv's order
    for (const experiment::TrialColumn& c : experiment::trial_columns())
      l.append(py::make_tuple(c.name, c.kind == experiment::ColumnKind::real    ? "real"
                                      : c.kind == experiment::ColumnKind::flag ? "flag"
                                                                                : "integer"));
    return l;
  });
  m.def("default_threads", [] { return default_threads().n; },
        "the CPUs this process may use, capped by SLURM_CPUS_PER_TASK (as the command line)");
  m.def("trace", &trace, py::arg("preset"), py::arg("overrides"), py::arg("trajectory"), py::arg("weights"),
        py::arg("seed"), py::arg("sample_dt"), py::arg("snapshot_at"));
  m.def("run", &run, py::arg("preset"), py::arg("overrides"), py::arg("trials"), py::arg("experiments"), py::arg("seed"),
        py::arg("threads"), py::arg("record_activity"), py::arg("activity_dt"));
  py::class_<Env>(m, "Env")
      .def(py::init([](const std::string& preset, const std::vector<std::string>& overrides, const py::int_& seed) {
             return std::make_unique<Env>(resolve(preset, overrides), in_range(seed, experiment::kSeedRange).cast<std::uint64_t>());
           }),
           py::arg("preset"), py::arg("overrides"), py::arg("seed"))
      .def("reset", &Env::reset, py::arg("seed") = py::none())
      .def("step", &Env::step, py::arg("heading"))
      .def("close", &Env::close);
}
