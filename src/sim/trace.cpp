#include "sim/trace.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>

#include "body/registry.hpp"
#include "common/stop.hpp"
#include "sim/closed_loop.hpp"
#include "sim/decision.hpp"
#include "sim/continuous_engine.hpp"
#include "sim/pose_source.hpp"
#include "sim/published_engine.hpp"
#include "sim/rng.hpp"

namespace revreplay::sim {


namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr double kGridTolerance = 1e-6;  // off_grid_row: of dt
constexpr std::size_t kStopPollRows = 1024;  // published rows between two polls of the stop flag (a power of two)

double eps_of(double t) { return 1e-9 * std::max(1.0, std::fabs(t)); }

double now() { return std::chrono::duration<double>(std::chrono::steady_clock::now().time_since_epoch()).count(); }

// CPU seconds of the calling thread: on a loaded machine the wall clock counts the other
// processes too.
double cpu_now() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

// Snapshot bookkeeping shared by both paths: snapshot k is taken at the last sample <= its time.
struct Snapshots {
  std::vector<double> times;
  std::vector<bool> done;
  explicit Snapshots(const std::vector<double>& t) : times(t), done(t.size(), false) {}
  // Called after recording a sample at ts; next_sample is the earliest time a later sample can
  // have (inf after the last one).
  template <class F>
  void after_sample(double ts, double next_sample, F&& take) {
    for (std::size_t k = 0; k < times.size(); ++k) {
      if (done[k] || ts > times[k] + eps_of(times[k])) continue;
      if (next_sample > times[k] + eps_of(times[k])) {
        take(k, ts);
        done[k] = true;
      }
    }
  }
};

// What both of the trace's clocks share (the counted one: a published iteration per row; the
// exact one: the continuous engines to every switch): the streams, the engine's events to the
// sink, the samples and snapshots through the Engine interface, and learn.exploration_y =
// sample's decisions with their clock's restart when a reward period ends.
class TraceDriver {
 public:
  TraceDriver(const model::Network& net, const TraceSpec& spec, TraceSink& sink, Engine& eng)
      : sink_(sink), eng_(eng), nsyn_(net.n_syn()), snaps_(spec.snapshot_times), replay_draws_(Rng(spec.seed, {streams::kTraceReplay})),
        disruption_draws_(Rng(spec.seed, {streams::kTraceDisruption})),
        rng_(spec.seed, {streams::kTraceDecisions}), dm_(net, rng_) {
    eng_.set_replay_draws(&replay_draws_);
    eng_.set_disruption_draws(&disruption_draws_);
  }

  // The engine's events (its protocol's log) to the sink, then cleared.
  void forward_events() {
    for (const EngineEvent& ev : eng_.events()) sink_.event(ev.t, ev.name);
    eng_.events().clear();
  }
  // A new decision clock (the start, the end of a reward period): no walk change yet.
  void restart_decisions(double heading) { dm_.start_trial(heading); }
  // A decision of learn.exploration_y = sample on the y~ now; the engine holds its y.
  void decide(double heading, double clock) {
    dm_.decide(eng_.ytilde(), heading, clock);
    eng_.set_held_y(dm_.y());
  }
  // The observation now as a sample, then the snapshots due (next_sample: the earliest time a
  // later sample can have, inf after the last one).
  void sample(double next_sample, TraceResult& res) {
    const Observation& o = eng_.observe();
    sink_.sample(o);
    ++res.samples;
    snaps_.after_sample(o.t, next_sample, [&](std::size_t idx, double ts) {
      const double* W = eng_.weights();  // (brings the closed-form columns up to date)
      sink_.snapshot(idx, ts, W, eng_.eligibility());
    });
  }
  void finish(TraceResult& res) {
    const double* W = eng_.weights();
    res.W_final.assign(W, W + nsyn_);
    const double* e = eng_.eligibility();
    res.e_final.assign(e, e + nsyn_);
  }

 private:
  TraceSink& sink_;
  Engine& eng_;
  int nsyn_;  // synapses (the weights' and the eligibility's length)
  Snapshots snaps_;
  ReplayDraws replay_draws_;
  ReplayDraws disruption_draws_;
  Rng rng_;
  DecisionMaker dm_;
};

TraceResult run_published(const model::Network& net, const std::vector<TrajectoryRow>& rows, const double* W0,
                          const TraceSpec& spec, TraceSink& sink) {
  const model::Params& p = net.params();
  PublishedEngine eng(net, W0);
  TraceDriver drv(net, spec, sink, eng);
  const bool sample_mode = p.exploration_y == model::ExplorationY::sample;
  const long per_decision = std::max(1L, std::lround(p.decision_interval / p.dt));
  long explore_iters = 0;
  drv.restart_decisions(rows.front().theta);

  TraceResult res;
  res.integrator = eng.integrator_name();
  const double t0 = rows.front().t;
  long k = 0;  // next sample index: s_k = t0 + k sample_dt
  int prev_reward = 0;
  double clock = now(), cpu_clock = cpu_now();
  bool clock_reward = false;
  for (std::size_t n = 0; n < rows.size(); ++n) {
    if ((n & (kStopPollRows - 1)) == 0 && stop_requested(spec.stop)) {
      res.interrupted = true;
      return res;
    }
    const TrajectoryRow& r = rows[n];
    const bool reward_row = r.reward != 0 || eng.phase() == Phase::goal;
    if (reward_row != clock_reward) {
      const double c = now(), u = cpu_now();
      (clock_reward ? res.reward_wall : res.explore_wall) += c - clock;
      (clock_reward ? res.reward_cpu : res.explore_cpu) += u - cpu_clock;
      clock = c;
      cpu_clock = u;
      clock_reward = reward_row;
    }
    const long periods = eng.protocol().periods();
    eng.row(r.t, r.x, r.y, r.theta, r.reward);
    const bool reset = eng.protocol().periods() != periods;  // a reward period ended
    drv.forward_events();
    if (n > 0) {
      const double h = r.t - rows[n - 1].t;
      (prev_reward != 0 ? res.reward_seconds : res.explore_seconds) += h;
    }
    prev_reward = r.reward;
    // Decision after the network step, on the y~ just computed (docs/model.md §N8.1).
    if (r.reward == 0 && eng.phase() == Phase::explore) {
      ++explore_iters;
      if (sample_mode && explore_iters % per_decision == 0) drv.decide(r.theta, explore_iters * p.dt);
    }
    if (reset) {
      explore_iters = 0;
      drv.restart_decisions(r.theta);
    }
    // Samples: row n is recorded when it reaches the next sample time.
    if (r.t >= t0 + double(k) * spec.sample_dt - eps_of(r.t)) {
      while (t0 + double(k) * spec.sample_dt <= r.t + eps_of(r.t)) ++k;
      drv.sample(n + 1 < rows.size() ? std::max(rows[n + 1].t, t0 + double(k) * spec.sample_dt) : kInf, res);
    }
  }
  (clock_reward ? res.reward_wall : res.explore_wall) += now() - clock;
  (clock_reward ? res.reward_cpu : res.explore_cpu) += cpu_now() - cpu_clock;
  drv.finish(res);
  res.stats.steps = long(rows.size());
  res.stats.rhs_evals = long(rows.size());
  return res;
}

TraceResult run_continuous(const model::Network& net, const std::vector<TrajectoryRow>& rows, const double* W0,
                           const TraceSpec& spec, TraceSink& sink) {
  const model::Params& p = net.params();
  const TrajectoryPath tp = trajectory_path(p, rows);
  const HermitePath& path = tp.path;
  const std::unique_ptr<ContinuousEngine> owner = make_continuous_engine(net, W0, path);
  ContinuousEngine& eng = *owner;
  eng.set_stop(spec.stop);
  TraceDriver drv(net, spec, sink, eng);
  std::size_t next_jump = 0;
  const bool sample_mode = p.exploration_y == model::ExplorationY::sample;

  // Rows where the reward column changes.
  std::vector<std::size_t> changes;
  for (std::size_t i = 1; i < rows.size(); ++i)
    if (rows[i].reward != rows[i - 1].reward) changes.push_back(i);
  std::size_t next_change = 0;
  int column = rows.front().reward;

  const double t0 = rows.front().t, t_end = rows.back().t;
  double explore_clock = 0;  // exploration time of the current trial (decisions)
  double next_decision = sample_mode ? p.decision_interval : kInf;
  drv.restart_decisions(rows.front().theta);

  eng.start(t0);
  auto apply_column = [&](int reward) { eng.apply_signal(reward); };
  apply_column(column);

  TraceResult res;
  res.integrator = eng.integrator_name();
  long k = 0;
  double t = t0;
  while (true) {
    if (stop_requested(spec.stop)) {
      res.interrupted = true;
      return res;
    }
    const double t_sample = t0 + double(k) * spec.sample_dt;
    const double t_change = std::min(next_change < changes.size() ? rows[changes[next_change]].t : kInf,
                                     next_jump < tp.jumps.size() ? rows[tp.jumps[next_jump]].t : kInf);
    const bool exploring = eng.phase() == Phase::explore;
    const double t_dec = exploring && sample_mode ? t + (next_decision - explore_clock) : kInf;
    const double target = std::min({t_sample <= t_end + eps_of(t_end) ? t_sample : kInf, t_change, t_dec, t_end});
    const double horizon = std::min({t_change, t_dec, t_end});
    const Phase before = eng.phase();
    const double c0 = now(), u0 = cpu_now();
    const integrate::Stats s0 = eng.stats();
    const ContinuousEngine::Stop stop = eng.advance(target, horizon);
    (before == Phase::explore ? res.explore_wall : res.reward_wall) += now() - c0;
    (before == Phase::explore ? res.explore_cpu : res.reward_cpu) += cpu_now() - u0;
    if (before != Phase::explore) {
      const integrate::Stats s1 = eng.stats();
      res.reward_steps += s1.steps - s0.steps;
      res.reward_resets += s1.resets - s0.resets;
    }
    const double dt_adv = eng.t() - t;
    (before == Phase::explore ? res.explore_seconds : res.reward_seconds) += dt_adv;
    if (before == Phase::explore) explore_clock += dt_adv;
    t = eng.t();
    if (stop == ContinuousEngine::Stop::internal) {
      if (eng.phase() == Phase::explore && before != Phase::explore) {
        // End of a reward period (reset): a new trial's decision clock; reward rows that
        // outlast the reset start a new reward period.
        explore_clock = 0;
        next_decision = p.decision_interval;
        drv.restart_decisions(path.pose_at(t).theta);
        // The column's value at t itself (a change may fall exactly on the reset).
        while (next_change < changes.size() && rows[changes[next_change]].t <= t + eps_of(t))
          column = rows[changes[next_change++]].reward;
        apply_column(column);
      }
      drv.forward_events();
      continue;
    }
    const double e = eps_of(t);
    if (next_jump < tp.jumps.size() && std::fabs(t - rows[tp.jumps[next_jump]].t) <= e) {
      ++next_jump;
      eng.pose_jumped();  // the place input jumps here: one restart
    }
    if (next_change < changes.size() && std::fabs(t - rows[changes[next_change]].t) <= e) {
      column = rows[changes[next_change]].reward;
      ++next_change;
      apply_column(column);
    }
    if (sample_mode && exploring && explore_clock >= next_decision - e) {
      drv.decide(path.pose_at(t).theta, explore_clock);
      next_decision += p.decision_interval;
    }
    drv.forward_events();
    if (std::fabs(t - t_sample) <= e) {
      ++k;
      const double next = t0 + double(k) * spec.sample_dt;
      drv.sample(next <= t_end + eps_of(t_end) ? next : kInf, res);
    }
    if (t >= t_end - eps_of(t_end) && t0 + double(k) * spec.sample_dt > t_end + eps_of(t_end)) break;
  }
  eng.check_finite("end of trace");
  drv.finish(res);
  res.stats = eng.stats();
  res.pose_jumps = long(tp.jumps.size());
  return res;
}

}  // namespace

TrajectoryPath trajectory_path(const model::Params& p, const std::vector<TrajectoryRow>& rows) {
  std::vector<double> ts(rows.size()), xs(rows.size()), ys(rows.size()), th(rows.size());
  for (std::size_t i = 0; i < rows.size(); ++i) {
    ts[i] = rows[i].t;
    xs[i] = rows[i].x;
    ys[i] = rows[i].y;
    th[i] = rows[i].theta;
  }
  TrajectoryPath out;
  // A move beyond what the body can make is a new start (body/registry.hpp, SpeedBounds).
  const body::SpeedBounds b = body::registry().at(p.body_model).bounds(body_config(p));
  out.jumps = find_pose_jumps(ts, xs, ys, th, b.linear, b.angular);
  out.path = HermitePath::from_samples(ts, xs, ys, th, out.jumps);
  return out;
}

std::vector<double> random_weights(const model::Network& net, std::uint64_t seed) {
  Rng rng(seed, {streams::kTraceWeights});
  return random_weights(net, rng);
}

std::vector<double> random_weights(const model::Network& net, Rng& rng) {
  const int na = net.n_action(), np = net.n_place();
  std::vector<double> W(std::size_t(net.n_syn()));
  for (int i = 0; i < na; ++i)
    for (int j = 0; j < np; ++j) W[std::size_t(j) * na + i] = rng.uniform();
  net.normalise_weights(W.data(), true);
  return W;
}

// (trace.hpp: the rows the published stepper sees at step dt.)
std::vector<TrajectoryRow> resample_rows(const std::vector<TrajectoryRow>& rows, const HermitePath& path, double reward_duration,
                                         double dt) {
  const double t0 = rows.front().t, t_end = rows.back().t;
  std::vector<TrajectoryRow> out;
  std::size_t k = 0;
  const long n = std::lround((t_end - t0) / dt);
  long reward_rows = 0;
  for (double tr = 0; tr <= reward_duration; tr += dt) ++reward_rows;
  long keep = 0;  // rows of the current goal visit still to be marked +1
  for (long i = 0; i <= n; ++i) {
    const double t = t0 + double(i) * dt;
    const std::size_t k_prev = k;
    while (k + 1 < rows.size() && rows[k + 1].t <= t + 1e-9) ++k;
    const body::Pose q = path.pose_at(t);
    int reward = rows[k].reward;
    const bool onset = reward > 0 && (i == 0 || out.back().reward <= 0) && (k != k_prev || i == 0);
    if (onset) keep = reward_rows;
    if (keep > 0) {
      reward = 1;
      --keep;
    }
    out.push_back({t, q.x, q.y, q.theta, reward});
  }
  return out;
}

std::size_t off_grid_row(const std::vector<TrajectoryRow>& rows, double dt) {
  for (std::size_t k = 1; k < rows.size(); ++k)
    if (std::fabs((rows[k].t - rows[k - 1].t) - dt) > kGridTolerance * dt) return k;
  return 0;
}

TraceResult run_trace(const model::Network& net, const std::vector<TrajectoryRow>& rows, const double* W0,
                      const TraceSpec& spec, TraceSink& sink) {
  const model::Params& p = net.params();
  try {
    if (model::published_loop(p)) return run_published(net, rows, W0, spec, sink);
    return run_continuous(net, rows, W0, spec, sink);
  } catch (const Stopped&) {  // (a poll inside one long integration)
    TraceResult res;
    res.interrupted = true;
    return res;
  }
}

}  // namespace revreplay::sim
