#include "experiment/replay_study.hpp"

#include <algorithm>
#include <cmath>
#include <csignal>
#include <limits>
#include <map>
#include <numbers>

#include "body/registry.hpp"
#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "experiment/runner.hpp"
#include "integrate/registry.hpp"
#include "io/csv.hpp"
#include "model/network.hpp"
#include "sim/closed_loop.hpp"

namespace revreplay::experiment {

namespace {

struct Recorder final : sim::TraceSink {
  explicit Recorder(int n_place) : rates(n_place), kPlace(n_place) {}
  sim::RateSeries rates;
  const int kPlace;
  std::vector<std::vector<double>> place;
  std::vector<std::pair<double, std::string>> events;
  void sample(const sim::TraceSample& s) override {
    rates.add(s.t, s.x);
    place.emplace_back(s.place_input, s.place_input + kPlace);
  }
  void event(double t, const std::string& n) override { events.emplace_back(t, n); }
  void snapshot(std::size_t, double, const double*, const double*) override {}
};

}  // namespace

std::vector<sim::TrajectoryRow> straight_path(const model::Params& p, double length, double heading, double reward_s) {
  // Entry point: the middle of the goal's lower edge; the path ends at the first row inside.
  const double ex = p.goal_x, ey = p.goal_y - p.goal_half_width;
  const double ux = std::cos(heading), uy = std::sin(heading);
  const double sx = ex - length * ux, sy = ey - length * uy;
  std::vector<sim::TrajectoryRow> rows;
  const double dt = 0.01, v = p.speed;
  double t = 0, x = sx, y = sy;
  const double theta = std::fmod(heading + 2 * std::numbers::pi, 2 * std::numbers::pi);
  while (!(std::fabs(x - p.goal_x) < p.goal_half_width && std::fabs(y - p.goal_y) < p.goal_half_width)) {
    rows.push_back({t, x, y, theta, 0});
    t = double(rows.size()) * dt;
    x = sx + v * t * ux;
    y = sy + v * t * uy;
  }
  const long n = std::lround(reward_s / dt);
  for (long k = 0; k < n; ++k) rows.push_back({double(rows.size()) * dt, x, y, theta, 1});
  return rows;
}

std::vector<ReplayEvent> analyse_path(const model::Params& p, const std::vector<sim::TrajectoryRow>& rows,
                                      const std::string& source, const std::string& condition, std::uint64_t seed,
                                      sim::RateSeries* rates_out) {
  const model::Network net(p);
  const std::vector<double> W0 = sim::random_weights(net, seed);
  Recorder rec(net.n_place());
  sim::TraceSpec spec;
  spec.sample_dt = 0.001;
  spec.seed = seed;
  sim::run_trace(net, rows, W0.data(), spec, rec);
  std::vector<ReplayEvent> out;
  // Arc length of the path as a function of time (the rows).
  std::vector<double> arc(rows.size(), 0.0);
  for (std::size_t i = 1; i < rows.size(); ++i) {
    const double d = std::hypot(rows[i].x - rows[i - 1].x, rows[i].y - rows[i - 1].y);
    arc[i] = arc[i - 1] + (d < 0.05 ? d : 0.0);  // pose jumps (new starts) add nothing
  }
  auto arc_at = [&](double t) {
    std::size_t i = 0;
    while (i + 1 < rows.size() && rows[i + 1].t <= t) ++i;
    return arc[i];
  };
  double prev_end = rows.front().t;
  for (const auto& [t_on, name] : rec.events) {
    if (name != "reward_on") continue;
    double t_inj = -1;
    for (const auto& [t, n] : rec.events)
      if (n == "replay_injection_start" && t >= t_on - 1e-9 && t < t_on + p.reward_duration) {
        t_inj = t;
        break;
      }
    if (t_inj < 0) continue;  // replay off
    // The visit window: this trial's exploration (since the previous reset).
    sim::RateSeries window(net.n_place());
    for (std::size_t k = 0; k < rec.rates.t.size(); ++k)
      if (rec.rates.t[k] >= prev_end && rec.rates.t[k] < t_on + p.reward_duration) window.add(rec.rates.t[k], rec.rates.x[k].data());
    std::size_t ki = 0;
    while (ki + 1 < rec.rates.t.size() && rec.rates.t[ki] < t_on + 0.5) ++ki;
    const sim::ReplaySequence s = sim::analyse_replay(window, t_on, t_inj - 0.0005, t_on + p.reward_duration,
                                                      rec.place[ki].data());
    ReplayEvent ev;
    ev.source = source;
    ev.condition = condition;
    ev.path_length = arc_at(t_on) - arc_at(prev_end);
    ev.visited = s.visited;
    ev.replayed = int(s.cells.size());
    ev.fraction = s.visited ? double(ev.replayed) / s.visited : 0.0;
    ev.rank_correlation = s.rank_correlation;
    if (!s.cells.empty()) {
      const auto [pmin, pmax] = std::minmax_element(s.peak_time.begin(), s.peak_time.end());
      ev.duration = *pmax - *pmin;
      double first = std::numeric_limits<double>::infinity();
      for (std::size_t k = 0; k < window.t.size(); ++k) {
        if (window.t[k] < t_inj) continue;
        for (int c : s.cells)
          if (window.x[k][c] > 1.0) first = std::min(first, window.t[k]);
      }
      ev.onset_latency = std::isfinite(first) ? first - t_inj : std::numeric_limits<double>::quiet_NaN();
      const auto [vmin, vmax] = std::minmax_element(s.visit_time.begin(), s.visit_time.end());
      const double replayed_len = arc_at(*vmax) - arc_at(*vmin);
      ev.replay_speed = ev.duration > 0 ? replayed_len / ev.duration : std::numeric_limits<double>::quiet_NaN();
      ev.compression = ev.duration > 0 ? (*vmax - *vmin) / ev.duration : std::numeric_limits<double>::quiet_NaN();
      double pr = 0;
      for (double r : s.peak_rate) pr += r / double(s.peak_rate.size());
      ev.mean_peak_rate = pr;
    }
    out.push_back(ev);
    prev_end = t_on + p.reward_duration;
  }
  if (rates_out) *rates_out = rec.rates;
  return out;
}

namespace {

std::string num(double v) {
  std::string s;
  io::append_number(s, v);
  return s;
}

void throw_if_stopped(const ReplayStudySpec& spec) {
  if (spec.stop && spec.stop->load()) throw interrupt::interrupted();
}

void append(std::vector<ReplayEvent>& to, const std::vector<ReplayEvent>& ev) { to.insert(to.end(), ev.begin(), ev.end()); }

using Conditions = std::vector<std::pair<std::string, model::Params>>;

// The conditions every source is analysed under: global inhibition off/on, each tau_e, each psi_max.
Conditions conditions(const model::Params& base, const ReplayStudySpec& spec) {
  Conditions conds;
  for (const std::string& i : {std::string("off"), std::string("on")}) {
    if (spec.inhibition != "both" && spec.inhibition != i) continue;
    model::Params p = base;
    p.inhibition = i == "on";
    conds.emplace_back("inhibition=" + i, p);
  }
  for (double te : spec.tau_es) {
    model::Params p = base;
    p.tau_e = te;
    conds.emplace_back("tau_e=" + num(te), p);
  }
  for (double pm : spec.psi_maxes) {
    model::Params p = base;
    p.psi_max = pm;
    conds.emplace_back("psi_max=" + num(pm), p);
  }
  return conds;
}

// Straight paths into the goal: every condition (with the reward period's raster for the longest
// path under the inhibition conditions), and replay timing, CVODE (1 ms samples) against the
// published 10 ms stepper.
void straight_paths(const model::Params& base, const ReplayStudySpec& spec, const Conditions& conds,
                    ReplayStudyResult& res) {
  const double heading = 60.0 * std::numbers::pi / 180.0;
  for (double L : spec.lengths) {
    throw_if_stopped(spec);
    const auto rows = straight_path(base, L, heading, base.reward_duration);
    const std::string src = "straight_" + num(L) + "m";
    for (const auto& [name, p] : conds) {
      sim::RateSeries rates;
      append(res.events, analyse_path(p, rows, src, name, spec.seed, &rates));
      if (L == spec.lengths.back() && name.rfind("inhibition=", 0) == 0) {
        ReplayRaster r;
        r.condition = name.substr(0, 10) + "_" + name.substr(11);
        r.rates.n = rates.n;
        for (std::size_t k = 0; k < rates.t.size(); ++k) {
          if (rates.t[k] < rows.back().t - p.reward_duration + 0.8) continue;
          r.rates.t.push_back(rates.t[k]);
          r.rates.x.push_back(rates.x[k]);
        }
        res.rasters.push_back(std::move(r));
      }
    }
    model::Params pub = base;
    pub.integrator = integrate::registry().index_of("euler");
    pub.euler_scheme = model::EulerScheme::published;
    pub.inhibition = false;
    model::Params cv = base;
    cv.inhibition = false;
    const auto a = analyse_path(cv, rows, src, "cvode", spec.seed);
    const auto b = analyse_path(pub, rows, src, "published", spec.seed);
    if (!a.empty() && !b.empty()) {
      res.timing.push_back({src, "replay_duration", -1, a[0].duration, b[0].duration, b[0].duration - a[0].duration});
      res.timing.push_back(
          {src, "onset_latency", -1, a[0].onset_latency, b[0].onset_latency, b[0].onset_latency - a[0].onset_latency});
    }
  }
}

// The goal visits of the prescribed paths, under every condition.
void prescribed_paths(const ReplayStudySpec& spec, const Conditions& conds, ReplayStudyResult& res) {
  for (const auto& [source, rows] : spec.paths)
    for (const auto& [name, p] : conds) {
      throw_if_stopped(spec);
      append(res.events, analyse_path(p, rows, source, name, spec.seed));
    }
}

// Records the poses and events of each trial of a closed-loop experiment.
struct TrialPaths final : sim::ExperimentObserver {
  std::map<int, std::vector<sim::TrajectoryRow>> rows;
  std::map<int, double> goal, start;
  bool wants_poses() const override { return true; }
  void trial_start(const sim::ExperimentSpec&, int trial, const double*) override { start[trial] = -1; }
  void pose(const sim::ExperimentSpec&, int trial, double t, const body::Pose& q, int reward) override {
    if (start[trial] < 0) start[trial] = t;
    rows[trial].push_back({t, q.x, q.y, q.theta, reward});
  }
  void event(const sim::ExperimentSpec&, int trial, double t, const std::string& name) override {
    if (name == "goal" && !goal.count(trial)) goal[trial] = t;
  }
};

// Closed-loop trials (continuous protocol, fast plain Euler network; the goal entry is exact),
// each trial's path traced on a fresh network.
void closed_loop_trials(const model::Params& base, const ReplayStudySpec& spec, ReplayStudyResult& res) {
  for (int k = 0; k < spec.runs; ++k) {
    throw_if_stopped(spec);
    model::Params loop = base;
    loop.integrator = integrate::registry().index_of("euler");
    loop.euler_scheme = model::EulerScheme::plain;
    loop.body_model = body::registry().index_of("kinematic");
    sim::ExperimentSpec es;
    es.index = k;
    es.seed = spec.seed;
    es.trials = 5;
    TrialPaths tp;
    const sim::ExperimentResult er = sim::run_experiment(loop, es, &tp);
    for (const auto& r : er.trials) {
      if (r.timed_out || !tp.goal.count(r.trial)) continue;
      std::vector<sim::TrajectoryRow> rows = tp.rows[r.trial];
      if (rows.size() < 10) continue;
      const double t0 = rows.front().t;
      for (auto& row : rows) row.t -= t0;
      const std::string source = "run" + std::to_string(k) + "_trial" + std::to_string(r.trial);
      // Goal entry: exact (on the pose path) against the first 10 ms grid point of the trial.
      const double exact = tp.goal[r.trial] - tp.start[r.trial];
      const double grid = std::ceil(exact / 0.01 - 1e-9) * 0.01;
      res.timing.push_back({source, "goal_entry", -1, exact, grid, grid - exact});
      // Keep exploration and the reward rows of this visit.
      std::vector<sim::TrajectoryRow> kept;
      for (const auto& row : rows)
        if (row.t <= exact + base.reward_duration + 1e-9) kept.push_back(row);
      append(res.events, analyse_path(base, kept, source, "closed_loop", spec.seed));
    }
  }
}

}  // namespace

ReplayStudyResult run_replay_study(const model::Params& p, const ReplayStudySpec& spec) {
  model::Params base = p;
  base.replay = true;
  base.integrator = integrate::registry().index_of("cvode");
  const Conditions conds = conditions(base, spec);
  ReplayStudyResult res;
  straight_paths(base, spec, conds, res);
  prescribed_paths(spec, conds, res);
  closed_loop_trials(base, spec, res);
  return res;
}

}  // namespace revreplay::experiment
