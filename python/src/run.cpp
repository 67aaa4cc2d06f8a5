// revreplay._core.run: `revreplay run` without files, on the command line's experiment runner
// (experiment::run_in_memory), with its recordings (activity, weights) in memory and a progress
// callback polled on the calling thread.
#include <chrono>
#include <optional>

#include "experiment/runner.hpp"
#include "experiment/trials.hpp"
#include "io/manifest.hpp"
#include "python/src/bindings.hpp"

namespace revreplay::python {
namespace {

// One experiment's recordings, and the run's count of finished trials (for the progress ETA).
struct Recorder final : sim::ExperimentObserver {
  int kPlace = 0, kAction = 0, kSyn = 0;  // the network's size (set_size)
  void set_size(const model::Params& p) {
    kPlace = model::place_count(p);
    kAction = p.action_count;
    kSyn = model::synapse_count(p);
  }
  double dt = 0;  // activity interval; 0: no activity
  bool record_weights = false;
  std::atomic<long>* trials_done = nullptr;
  std::vector<std::int32_t> trial, reward, ev_trial;
  std::vector<double> t, pose, action, rates, ev_t;
  std::vector<std::string> ev_name;
  std::vector<std::vector<double>> W;  // column-major A x N: the initial weights, then after each trial

  void trial_start(const sim::ExperimentSpec&, int tr, const double* w) override {
    if (record_weights && tr == 1) W.emplace_back(w, w + kSyn);
  }
  void trial_done(const sim::ExperimentSpec&, const sim::TrialRecord&, const double* w) override {
    trials_done->fetch_add(1, std::memory_order_relaxed);
    if (record_weights) W.emplace_back(w, w + kSyn);
  }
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
  py::dict activity_arrays(const model::Params& p, int k) const {
    py::dict d;
    d["experiment"] = k;
    d["trial"] = array1(trial);
    d["t"] = array1(t);
    d["pose"] = array2(pose, t.size(), 3);
    d["reward"] = array1(reward);
    d["action"] = array2(action, t.size(), 2);
    d["rates"] = array2(rates, t.size(), kPlace);
    d["event_trial"] = array1(ev_trial);
    d["event_t"] = array1(ev_t);
    d["event_name"] = ev_name;
    d["cells"] = cell_centres(p);
    return d;
  }
  py::array_t<double> weights() const {  // (trials + 1, A, N): action cell x place cell
    py::array_t<double> a({W.size(), std::size_t(kAction), std::size_t(kPlace)});
    double* d = a.mutable_data();
    for (const std::vector<double>& w : W)
      for (int i = 0; i < kAction; ++i)
        for (int j = 0; j < kPlace; ++j) *d++ = w[std::size_t(j) * kAction + i];
    return a;
  }
};

py::dict run(const std::string& preset, const std::vector<std::string>& overrides, const py::int_& trials,
             const py::int_& experiments, const py::int_& seed, const py::int_& threads, bool record_activity,
             double activity_dt, bool record_weights, const py::object& tick) {
  experiment::RunSpec e;  // as `revreplay run` builds it: condition 0; its recordings enter config_sha256
  e.params = resolve(preset, overrides);
  e.trials = in_range(trials, experiment::kTrialsRange).cast<int>();
  e.experiments = in_range(experiments, experiment::kExperimentsRange).cast<int>();
  e.seed = in_range(seed, experiment::kSeedRange).cast<std::uint64_t>();
  e.threads = in_range(threads, experiment::kThreadsRange).cast<int>();
  if (record_activity) experiment::check(experiment::kActivityDtRange, activity_dt, "activity_dt");
  e.record_activity = record_activity;
  e.record_weights = record_weights;
  e.activity_dt = activity_dt;
  const std::size_t n = std::size_t(e.experiments);
  std::vector<Recorder> recorders(n);
  std::atomic<long> trials_done{0};
  for (Recorder& r : recorders) {
    r.set_size(e.params);
    r.dt = record_activity ? activity_dt : 0.0;
    r.record_weights = record_weights;
    r.trials_done = &trials_done;
  }
  // A pending signal (Ctrl-C) or an exception of the progress callback stops the run; what
  // finished is returned with it (Python raises it with the finished experiments).
  std::optional<py::error_already_set> error;
  const auto started = std::chrono::steady_clock::now();
  experiment::RunOutcome o;
  {
    // The experiment runner's workers, as the command line's; this thread polls.
    py::gil_scoped_release release;
    o = experiment::run_in_memory(e, [&](int k) { return &recorders[std::size_t(k)]; }, [&](int finished) {
      py::gil_scoped_acquire acquire;
      try {
        if (PyErr_CheckSignals() != 0) throw py::error_already_set();
        if (!tick.is_none())
          tick(finished, trials_done.load(), std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count());
        return true;
      } catch (py::error_already_set& err) {
        error.emplace(std::move(err));
        return false;
      }
    });
  }
  const auto& columns = experiment::trial_columns();
  std::vector<std::vector<double>> values(columns.size());
  std::vector<std::string> failures(n);
  for (const experiment::Failure& f : o.failures) failures[std::size_t(f.experiment)] = f.message;
  py::list failed, activity, weights, done;
  for (std::size_t k = 0; k < n; ++k) {
    if (!failures[k].empty()) failed.append(py::make_tuple(int(k), failures[k]));
    if (o.done[k]) done.append(int(k));
    for (const auto& r : o.trials[k])
      for (std::size_t c = 0; c < values.size(); ++c) values[c].push_back(columns[c].get(r));
    const bool whole = o.done[k] && failures[k].empty();
    if (record_activity) activity.append(whole ? recorders[k].activity_arrays(e.params, int(k)) : py::dict());
    if (record_weights) weights.append(whole ? py::object(recorders[k].weights()) : py::object(py::none()));
  }
  py::dict cols;  // the columns of trials.csv, in its order (integers as int64, as pandas reads them)
  for (std::size_t c = 0; c < values.size(); ++c) {
    if (columns[c].kind == experiment::ColumnKind::real) cols[columns[c].name] = array1(values[c]);
    else cols[columns[c].name] = array1(std::vector<std::int64_t>(values[c].begin(), values[c].end()));
  }
  py::dict out;
  out["columns"] = cols;
  out["failures"] = failed;
  out["done"] = done;
  out["activity"] = activity;
  out["weights"] = weights;
  out["config"] = io::params_json(e.params);
  out["config_sha256"] = experiment::run_provenance(e).digest;
  out["completed"] = o.completed;
  out["interrupted"] = o.interrupted;
  out["error"] = error ? error->value() : py::object(py::none());
  out["simulated_seconds"] = o.simulated_seconds;
  out["wall_seconds"] = o.wall_seconds;
  return out;
}

}  // namespace

void bind_run(py::module_& m) {
  m.def("run", &run, py::arg("preset"), py::arg("overrides"), py::arg("trials"), py::arg("experiments"), py::arg("seed"),
        py::arg("threads"), py::arg("record_activity"), py::arg("activity_dt"), py::arg("record_weights"), py::arg("tick"));
}

}  // namespace revreplay::python
