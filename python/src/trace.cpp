// revreplay._core.trace: `revreplay trace` without files (python/revreplay/__init__.py: trace()).
#include <cctype>
#include <chrono>
#include <cmath>
#include <exception>
#include <thread>
#include <tuple>

#include "common/errors.hpp"
#include "common/number.hpp"
#include "io/csv.hpp"
#include "io/manifest.hpp"
#include "model/network.hpp"
#include "python/src/bindings.hpp"
#include "sim/trace.hpp"

namespace revreplay::python {
namespace {

struct Collect final : sim::TraceSink {
  int kPlace, kAction, kSyn;  // the network's size
  explicit Collect(const model::Network& net) : kPlace(net.n_place()), kAction(net.n_action()), kSyn(net.n_syn()) {}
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

using Trajectory = py::array_t<double, py::array::c_style | py::array::forcecast>;

// The trajectory array as the CSV text `trace` reads, so it is checked by the same parser
// (messages name "trajectory array" and the CSV line: row k of the array is line k + 2).
std::string trajectory_text(const Trajectory& a) {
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

std::vector<sim::TrajectoryRow> parse_rows(const Trajectory& trajectory) {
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
}

std::vector<double> initial_weights(const py::object& weights, const model::Network& net, std::uint64_t seed) {
  if (weights.is_none()) return sim::random_weights(net, seed);
  const auto w = weights.cast<py::array_t<double, py::array::c_style | py::array::forcecast>>();
  const int kAction = net.n_action(), kPlace = net.n_place();
  if (w.ndim() != 2 || w.shape(0) != kAction || w.shape(1) != kPlace)
    throw InputError("weights: expected an array of shape (" + std::to_string(kAction) + ", " + std::to_string(kPlace) +
                     ") (action cells x place cells: action.count x place.grid_n^2), got " +
                     (w.ndim() == 2 ? "(" + std::to_string(w.shape(0)) + ", " + std::to_string(w.shape(1)) + ")"
                                    : std::to_string(w.ndim()) + " dimension(s)"));
  std::string text;
  for (int i = 0; i < kAction; ++i) {
    for (int j = 0; j < kPlace; ++j) {
      if (j) text += ',';
      io::append_number(text, w.data()[i * kPlace + j]);
    }
    text += '\n';
  }
  return io::parse_weights(text, "weights array", kAction, kPlace);
}

// The published stepper reads row n as iteration n and records at most one sample a row: rows
// off the numerics.dt grid are resampled onto it (`resample`) or refused, and a sample_dt that
// is not a whole number of iterations is refused (it would not be honoured). Returns the number
// of rows resampled from (0: the rows are used as given).
std::size_t published_rows(const model::Params& p, std::vector<sim::TrajectoryRow>& rows, double sample_dt, bool resample) {
  const double dt = p.dt;
  const double per = sample_dt / dt;
  if (std::fabs(per - std::round(per)) > 1e-6 * per || std::round(per) < 1)
    throw InputError("sample_dt " + number_general(sample_dt, 6) + " s: the published stepper (integrator euler, scheme published) "
                     "records at most one sample per iteration, so sample_dt must be a whole number of numerics.dt = " +
                     number_general(dt, 6) + " s");
  const std::size_t k = sim::off_grid_row(rows, dt);
  if (k == 0) return 0;
  if (!resample)
    throw InputError("trajectory rows " + std::to_string(k - 1) + " and " + std::to_string(k) + " are " +
                     number_general(rows[k].t - rows[k - 1].t, 6) + " s apart, but the published stepper (integrator euler, "
                     "scheme published) reads row n as iteration n, numerics.dt = " + number_general(dt, 6) +
                     " s apart: give rows on that grid, resample=True (the pose interpolant on the grid, each row's reward), or "
                     "integrator=\"cvode\"");
  const std::size_t n = rows.size();
  rows = sim::resample_rows(rows, sim::trajectory_path(p, rows).path, p.reward_duration, dt);
  return n;
}

py::dict trace(const std::string& preset, const std::vector<std::string>& overrides, const Trajectory& trajectory,
               const py::object& weights, const py::int_& seed_arg, double sample_dt, const std::vector<double>& snapshot_at,
               bool resample) {
  const model::Params p = resolve(preset, overrides);
  const std::uint64_t seed = in_range(seed_arg, experiment::kSeedRange).cast<std::uint64_t>();
  std::vector<sim::TrajectoryRow> rows = parse_rows(trajectory);
  const model::Network net(p);
  const std::vector<double> W0 = initial_weights(weights, net, seed);
  if (!(sample_dt > 0) || !std::isfinite(sample_dt)) throw InputError("sample_dt " + number_fixed(sample_dt) + " must be > 0");
  for (std::size_t k = 0; k < snapshot_at.size(); ++k) {
    if (!std::isfinite(snapshot_at[k]) || snapshot_at[k] < rows.front().t)
      throw InputError("snapshot_at " + number_fixed(snapshot_at[k]) + " is before the first sample or not finite");
    for (std::size_t j = 0; j < k; ++j)
      if (snapshot_at[j] == snapshot_at[k]) throw InputError("snapshot_at " + number_fixed(snapshot_at[k]) + " is given twice");
  }
  const std::size_t resampled_from = model::published_loop(p) ? published_rows(p, rows, sample_dt, resample) : 0;
  sim::TraceSpec spec;
  spec.seed = seed;
  spec.sample_dt = sample_dt;
  spec.snapshot_times = snapshot_at;
  std::atomic<bool> stop{false};
  spec.stop = &stop;
  Collect sink(net);
  const int kPlace = net.n_place(), kAction = net.n_action();
  sim::TraceResult res;
  std::exception_ptr err;
  std::atomic<bool> running{true};
  std::mutex m;
  std::condition_variable cv;
  const auto started = std::chrono::steady_clock::now();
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
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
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
  out["weights_final"] = weights_array(res.W_final.data(), kAction, kPlace);
  out["elig_final"] = weights_array(res.e_final.data(), kAction, kPlace);
  out["event_t"] = array1(sink.ev_t);
  out["event_name"] = sink.ev_name;
  py::list snaps;
  for (const auto& [tt, W, e] : sink.snaps) snaps.append(py::make_tuple(tt, weights_array(W.data(), kAction, kPlace), weights_array(e.data(), kAction, kPlace)));
  out["snapshots"] = snaps;
  out["cells"] = cell_centres(p);
  py::dict stats;
  stats["integrator"] = res.integrator;
  stats["steps"] = res.stats.steps;
  stats["rhs_evals"] = res.stats.rhs_evals;
  stats["resets"] = res.stats.resets;
  stats["pose_jumps"] = res.pose_jumps;
  out["stats"] = stats;
  // What `revreplay trace`'s manifest says of the run ("run") and its inputs.
  py::dict run;
  run["integrator"] = res.integrator;
  run["samples"] = res.samples;
  run["pose_jumps"] = res.pose_jumps;
  run["sample_dt"] = sample_dt;
  run["simulated_seconds"] = rows.back().t - rows.front().t;
  run["exploration_seconds"] = res.explore_seconds;
  run["reward_seconds"] = res.reward_seconds;
  run["wall_seconds"] = wall;
  run["real_time_factor"] = wall > 0 ? (rows.back().t - rows.front().t) / wall : 0.0;
  run["rows"] = rows.size();
  run["resampled_from_rows"] = resampled_from;
  out["run"] = run;
  out["config"] = io::params_json(p);
  return out;
}

}  // namespace

void bind_trace(py::module_& m) {
  m.def("trace", &trace, py::arg("preset"), py::arg("overrides"), py::arg("trajectory"), py::arg("weights"), py::arg("seed"),
        py::arg("sample_dt"), py::arg("snapshot_at"), py::arg("resample"));
}

}  // namespace revreplay::python
