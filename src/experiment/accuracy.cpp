#include "experiment/accuracy.hpp"

#include <algorithm>
#include <array>
#include <chrono>
#include <csignal>
#include <cmath>
#include <cstdio>
#include <limits>

#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "common/number.hpp"
#include "io/config.hpp"
#include "io/csv.hpp"
#include "model/network.hpp"
#include "sim/pose_source.hpp"

namespace revreplay::experiment {

const char* const kBlockNames[7] = {"I", "x", "D", "F", "psi", "e", "W"};

namespace {

struct State {
  std::vector<double> b[7];  // blocks
};

// Captures the full state at the comparison times (samples on a grid that contains them).
struct Capture final : sim::TraceSink {
  const std::vector<double>& times;
  std::vector<State> at;
  std::vector<bool> got;
  const int kPlace, kSyn;  // the network's size
  Capture(const std::vector<double>& t, const model::Network& net)
      : times(t), at(t.size()), got(t.size(), false), kPlace(net.n_place()), kSyn(net.n_syn()) {}
  int index(double t) const {
    for (std::size_t k = 0; k < times.size(); ++k)
      if (std::fabs(times[k] - t) < 1e-7) return int(k);
    return -1;
  }
  void sample(const sim::TraceSample& s) override {
    const int k = index(s.t);
    if (k < 0) return;
    State& st = at[std::size_t(k)];
    st.b[0].assign(s.I, s.I + kPlace);
    st.b[1].assign(s.x, s.x + kPlace);
    st.b[2].assign(s.D, s.D + kPlace);
    st.b[3].assign(s.F, s.F + kPlace);
    st.b[4].assign(s.psi, s.psi + kPlace);
  }
  void event(double, const std::string&) override {}
  void snapshot(std::size_t k, double t, const double* W, const double* e) override {
    if (std::fabs(t - times[k]) > 1e-7) return;  // only exact grid hits
    at[k].b[5].assign(e, e + kSyn);
    at[k].b[6].assign(W, W + kSyn);
    got[k] = true;
  }
};

double rel(const std::vector<double>& a, const std::vector<double>& r) {
  if (a.size() != r.size() || a.empty()) return std::numeric_limits<double>::quiet_NaN();
  double num = 0, den = 0;
  for (std::size_t i = 0; i < a.size(); ++i) {
    num += (a[i] - r[i]) * (a[i] - r[i]);
    den += r[i] * r[i];
  }
  return den > 0 ? std::sqrt(num / den) : std::sqrt(num);
}

double fit_slope(const std::vector<double>& x, const std::vector<double>& y) {
  double sx = 0, sy = 0, sxx = 0, sxy = 0;
  int n = 0;
  for (std::size_t i = 0; i < x.size(); ++i) {
    if (!(y[i] > 0) || !std::isfinite(y[i])) continue;
    const double lx = std::log(x[i]), ly = std::log(y[i]);
    sx += lx;
    sy += ly;
    sxx += lx * lx;
    sxy += lx * ly;
    ++n;
  }
  if (n < 2) return std::numeric_limits<double>::quiet_NaN();
  return (n * sxy - sx * sy) / (n * sxx - sx * sx);
}

}  // namespace

namespace {

// The comparison times (on the grid `g` from t0) and the reward periods' (before, after) times.
void choose_times(const std::vector<sim::TrajectoryRow>& rows, const std::vector<std::size_t>& jumps, double g,
                  AccuracyResult& res, std::vector<std::pair<double, double>>& periods) {
  const double t0 = rows.front().t, t_end = rows.back().t;
  for (std::size_t k = 0; k < rows.size(); ++k) {
    const int prev = k ? rows[k - 1].reward : 0;
    if (rows[k].reward < 0 && prev >= 0) res.wall_onsets.push_back(rows[k].t);
    if (rows[k].reward > 0 && prev <= 0) res.reward_onsets.push_back(rows[k].t);
  }
  for (std::size_t k : jumps) res.pose_jumps.push_back(rows[k].t);
  auto on_grid = [&](double t) { return t0 + std::floor((t - t0) / g + 1e-9) * g; };
  std::vector<double> cand, events;
  for (double t : res.wall_onsets) cand.push_back(t - 0.1);
  for (double t : res.reward_onsets) {
    for (double d : {-0.1, 1.0, 1.5, 1.9}) cand.push_back(t + d);
    periods.emplace_back(on_grid(t - 0.1), on_grid(std::min(t + 1.9, t_end)));
  }
  for (double t : res.pose_jumps) {
    cand.push_back(t - 0.1);
    cand.push_back(t + 0.5);
  }
  events.insert(events.end(), res.wall_onsets.begin(), res.wall_onsets.end());
  events.insert(events.end(), res.reward_onsets.begin(), res.reward_onsets.end());
  events.insert(events.end(), res.pose_jumps.begin(), res.pose_jumps.end());
  if (events.empty()) {
    cand = {t0 + (t_end - t0) / 4, t0 + (t_end - t0) / 2, t0 + 3 * (t_end - t0) / 4};
  } else {
    events.push_back(t0);
    events.push_back(t_end);
    std::sort(events.begin(), events.end());
    for (std::size_t i = 0; i + 1 < events.size(); ++i)
      if (events[i + 1] - events[i] > 4.0) cand.push_back(0.5 * (events[i] + events[i + 1]));
    cand.push_back(t_end - 0.1);  // (not the last row itself: the interpolant's end derivative is one-sided)
  }
  std::vector<double> grid;
  for (double t : cand) {
    const double tg = on_grid(std::min(t, t_end));
    if (tg > t0 + 1e-9) grid.push_back(tg);
  }
  std::sort(grid.begin(), grid.end());
  for (double t : grid)
    if (res.times.empty() || t > res.times.back() + 1e-9) res.times.push_back(t);
}

int time_index(const std::vector<double>& times, double t) {
  for (std::size_t k = 0; k < times.size(); ++k)
    if (std::fabs(times[k] - t) < 1e-7) return int(k);
  return -1;
}

}  // namespace

namespace {

// The grid of the comparison times: the coarsest dt (every run samples there), which every
// other dt must divide.
double comparison_grid(const std::vector<double>& dts) {
  const double g = *std::max_element(dts.begin(), dts.end());
  for (double dt : dts) {
    const double r = g / dt;
    if (std::fabs(r - std::round(r)) > 1e-6 * r)
      throw InputError("--dts: every step must divide the largest (" + number_fixed(g) + " s), so that all runs sample the comparison times; " +
                       number_fixed(dt) + " does not");
  }
  return g;
}

// Fills row.err and row.err_dW: the errors of `a` against the reference `ref`.
void block_errors(AccuracyRow& row, const std::vector<State>& a, const std::vector<State>& ref,
                  const std::vector<double>& times, const std::vector<std::pair<double, double>>& periods) {
  // Block error: the largest distance over the comparison times, relative to the block's
  // largest reference norm over those times (a block that is ~0 at one time, like I after a
  // replay, then does not inflate the error).
  for (int b = 0; b < 7; ++b) {
    double num = 0, den = 0;
    for (std::size_t k = 0; k < a.size(); ++k) {
      double d2 = 0, r2 = 0;
      for (std::size_t i = 0; i < a[k].b[b].size(); ++i) {
        d2 += (a[k].b[b][i] - ref[k].b[b][i]) * (a[k].b[b][i] - ref[k].b[b][i]);
        r2 += ref[k].b[b][i] * ref[k].b[b][i];
      }
      num = std::max(num, std::sqrt(d2));
      den = std::max(den, std::sqrt(r2));
    }
    row.err[b] = den > 0 ? num / den : num;
  }
  // The weight change of each reward period: W(t_on + 1.9) - W(t_on - 0.1); the largest error.
  row.err_dW = 0;
  for (const auto& [ta, tb] : periods) {
    const int k0 = time_index(times, ta), k1 = time_index(times, tb);
    if (k0 < 0 || k1 < 0 || k1 <= k0) continue;
    const std::size_t kSyn = a[std::size_t(k1)].b[6].size();
    std::vector<double> da(kSyn), dr(kSyn);
    for (std::size_t n = 0; n < kSyn; ++n) {
      da[n] = a[std::size_t(k1)].b[6][n] - a[std::size_t(k0)].b[6][n];
      dr[n] = ref[std::size_t(k1)].b[6][n] - ref[std::size_t(k0)].b[6][n];
    }
    row.err_dW = std::max(row.err_dW, rel(da, dr));
  }
}

std::string number_text(double v) {
  std::string s;
  io::append_number(s, v);
  return s;
}

std::vector<std::string> cvode_overrides(double rtol) {
  return {"numerics.integrator=cvode", "numerics.rtol=" + number_text(rtol), "numerics.atol=" + number_text(rtol * 1e-2)};
}

std::vector<std::string> euler_overrides(const char* scheme, double dt) {
  return {"numerics.integrator=euler", std::string("numerics.euler_scheme=") + scheme, "numerics.dt=" + number_text(dt)};
}

double max_error(const AccuracyRow& r) { return *std::max_element(r.err, r.err + 7); }

// The fitted orders of plain Euler and the published stepper over dt <= 0.005.
void fit_orders(const std::vector<double>& dts, const std::vector<double>& e_plain, const std::vector<double>& e_pub,
                AccuracyResult& res) {
  std::vector<double> xs2, yp, yq;
  for (std::size_t i = 0; i < dts.size(); ++i)
    if (dts[i] <= 0.005 + 1e-12) {
      xs2.push_back(dts[i]);
      yp.push_back(e_plain[i]);
      yq.push_back(e_pub[i]);
    }
  res.euler_order = fit_slope(xs2, yp);
  res.published_order = fit_slope(xs2, yq);
}

// One study: the trajectory, its initial weights and comparison times; run() traces it with
// one method and captures the state at those times.
struct Study {
  const model::Params& base;
  const AccuracySpec& spec;
  const std::vector<double>& times;
  double grid;
  std::vector<double> W0;
  bool progress;

  void say(const char* what, double v) const {
    if (progress) std::fprintf(stderr, "accuracy: %s %s\n", what, number_general(v).c_str());
  }

  // Traces `rows` with the base parameters and `overrides`; fills row's cost columns.
  std::vector<State> run(const std::vector<std::string>& overrides, const std::vector<sim::TrajectoryRow>& rows,
                         AccuracyRow& row) const {
    model::Params p = base;
    for (const auto& o : overrides) io::apply_override(p, o, "accuracy");
    const model::Network net(p);
    Capture cap(times, net);
    sim::TraceSpec ts2;
    ts2.sample_dt = grid;
    ts2.snapshot_times = times;
    ts2.seed = spec.seed;
    ts2.stop = spec.stop;
    const auto c0 = std::chrono::steady_clock::now();
    const sim::TraceResult tr = sim::run_trace(net, rows, W0.data(), ts2, cap);
    row.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - c0).count();
    row.steps = tr.stats.steps;
    row.rhs_evals = tr.stats.rhs_evals;
    if (tr.interrupted) throw interrupt::interrupted();
    for (std::size_t k = 0; k < times.size(); ++k)
      if (!cap.got[k]) throw NumericalError("accuracy: no sample at t = " + number_fixed(times[k]));
    return cap.at;
  }
};

}  // namespace

AccuracyResult run_accuracy(const model::Params& base, const std::vector<sim::TrajectoryRow>& rows,
                            const AccuracySpec& spec, bool progress) {
  AccuracyResult res;
  res.dts = spec.dts;
  res.rtols = spec.rtols;
  // Comparison times on the grid of the coarsest dt.
  const double g = comparison_grid(spec.dts);
  const sim::TrajectoryPath tpath = sim::trajectory_path(base, rows);
  std::vector<std::pair<double, double>> periods;
  choose_times(rows, tpath.jumps, g, res, periods);
  const model::Network base_net(base);
  const Study study{base, spec, res.times, g, sim::random_weights(base_net, spec.seed), progress};

  // The reference and its confirmation at a tighter tolerance.
  AccuracyRow ref_row;
  ref_row.method = "reference";
  ref_row.value = spec.ref_rtol;
  study.say("reference rtol", spec.ref_rtol);
  const std::vector<State> ref = study.run(cvode_overrides(spec.ref_rtol), rows, ref_row);
  AccuracyRow check;
  check.method = "cvode";
  check.value = spec.check_rtol;
  study.say("confirmation rtol", spec.check_rtol);
  const std::vector<State> tight = study.run(cvode_overrides(spec.check_rtol), rows, check);
  block_errors(check, tight, ref, res.times, periods);
  res.reference_vs_tighter = max_error(check);
  res.rows.push_back(ref_row);
  res.rows.push_back(check);
  // CVODE at each rtol.
  for (double rtol : spec.rtols) {
    AccuracyRow r;
    r.method = "cvode";
    r.value = rtol;
    study.say("cvode rtol", rtol);
    block_errors(r, study.run(cvode_overrides(rtol), rows, r), ref, res.times, periods);
    res.rows.push_back(r);
  }
  // Plain Euler and the published stepper at each dt.
  std::vector<double> e_plain, e_pub;
  for (double dt : spec.dts) {
    AccuracyRow r;
    r.method = "euler_plain";
    r.value = dt;
    study.say("plain Euler dt", dt);
    block_errors(r, study.run(euler_overrides("plain", dt), rows, r), ref, res.times, periods);
    res.rows.push_back(r);
    e_plain.push_back(max_error(r));
    AccuracyRow q;
    q.method = "euler_published";
    q.value = dt;
    study.say("published stepper dt", dt);
    block_errors(q, study.run(euler_overrides("published", dt), sim::resample_rows(rows, tpath.path, base.reward_duration, dt), q),
                 ref, res.times, periods);
    res.rows.push_back(q);
    e_pub.push_back(max_error(q));
  }
  fit_orders(spec.dts, e_plain, e_pub, res);
  return res;
}

}  // namespace revreplay::experiment
