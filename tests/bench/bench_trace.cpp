// Trace-mode speed: simulated seconds per wall second on one core, exploration and reward
// periods separately (reward periods include the wall manoeuvres' frozen time), on
//   Winding  the winding path with a wall hit and two goal visits (validation/trajectories/
//            winding_two_goals.csv);
//   Long     a 60-trial trajectory of the published loop (kinematic body, seed 3: 674 s, 60
//            goal visits, 22 wall hits, a new start - a pose jump - at every trial), generated
//            here, the same rows that `revreplay run --trials 60 --experiments 1 --seed 3
//            --integrator euler --body kinematic --record-trajectory` writes.
// Targets (issue: CVODE speed): CVODE Adams rtol 1e-6 on Long >= 1,000x overall, reward periods
// >= 300x; the published stepper >= 10,000x.
#include <benchmark/benchmark.h>

#include "io/config.hpp"
#include "io/csv.hpp"
#include "model/network.hpp"
#include "sim/closed_loop.hpp"
#include "sim/trace.hpp"
#include "bench_support.hpp"

using namespace revreplay;

namespace {

const std::vector<sim::TrajectoryRow>& winding() {
  static const auto rows = bench::trajectory("winding_two_goals");
  return rows;
}

struct PoseRecorder final : sim::ExperimentObserver {
  std::vector<sim::TrajectoryRow> rows;
  bool wants_poses() const override { return true; }
  void pose(const sim::ExperimentSpec&, int, double t, const body::Pose& q, int reward) override {
    rows.push_back({t, q.x, q.y, q.theta, reward});
  }
};

const std::vector<sim::TrajectoryRow>& long_path() {
  static const auto rows = [] {
    const model::Params p = io::resolve("reference", {"numerics.integrator=euler", "body.model=kinematic"}).params;
    sim::ExperimentSpec spec;
    spec.seed = 3;
    spec.trials = 60;
    PoseRecorder rec;
    sim::run_experiment(p, spec, &rec);
    return rec.rows;
  }();
  return rows;
}

void run(benchmark::State& state, const std::vector<std::string>& overrides,
         const std::vector<sim::TrajectoryRow>& (*path)() = winding) {
  bench::TraceBench b(overrides);
  double ew = 0, rw = 0, es = 0, rs = 0, ec = 0, rc = 0;
  long steps = 0, restarts = 0, rsteps = 0, rresets = 0, visits = 0;
  double state_size = 0;
  for (auto _ : state) {
    const sim::TraceResult r = b.run(path());
    ew += r.explore_wall;
    rw += r.reward_wall;
    es += r.explore_seconds;
    rs += r.reward_seconds;
    ec += r.explore_cpu;
    rc += r.reward_cpu;
    rsteps += r.reward_steps;
    rresets += r.reward_resets;
    for (std::size_t k = 1; k < path().size(); ++k) visits += path()[k].reward > 0 && path()[k - 1].reward <= 0;
    steps += r.stats.steps;
    restarts += r.stats.resets;
    state_size = b.mean_state(r);
    benchmark::DoNotOptimize(r.W_final.data());
  }
  state.counters["x_realtime"] = (es + rs) / (ew + rw);
  state.counters["x_explore"] = es / ew;
  state.counters["x_reward"] = rs / rw;
  state.counters["steps_per_sim_s"] = double(steps) / (es + rs);
  state.counters["restarts_per_sim_s"] = double(restarts) / (es + rs);
  state.counters["mean_state"] = state_size;
  // CPU time of the tracing thread (the machine may be shared) and the per-visit budget: steps
  // in reward periods (wall manoeuvres included) and restarts per goal visit, cost per step.
  state.counters["cpu_x_realtime"] = (es + rs) / (ec + rc);
  state.counters["cpu_x_explore"] = es / ec;
  state.counters["cpu_x_reward"] = rs / rc;
  if (visits > 0) {
    state.counters["reward_steps_per_visit"] = double(rsteps) / double(visits);
    state.counters["reward_restarts_per_visit"] = double(rresets) / double(visits);
  }
  if (steps > 0) state.counters["cpu_us_per_step"] = 1e6 * (ec + rc) / double(steps);
}

}  // namespace

static void BM_PublishedStepper(benchmark::State& s) { run(s, {"numerics.integrator=euler"}); }
static void BM_LongCvodeAdams(benchmark::State& s) {
  run(s, {"numerics.integrator=cvode", "numerics.method=adams"}, long_path);
}
static void BM_LongPublishedStepper(benchmark::State& s) { run(s, {"numerics.integrator=euler"}, long_path); }
BENCHMARK(BM_LongCvodeAdams)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_LongPublishedStepper)->Unit(benchmark::kMillisecond)->MinTime(1.0);
static void BM_CvodeAdams(benchmark::State& s) { run(s, {"numerics.integrator=cvode", "numerics.method=adams"}); }
static void BM_CvodeAdamsOrder(benchmark::State& s) {
  run(s, {"numerics.integrator=cvode", "numerics.method=adams", "numerics.max_order=" + std::to_string(s.range(0))});
}
BENCHMARK(BM_CvodeAdamsOrder)->Arg(3)->Arg(4)->Arg(5)->Arg(6)->Arg(8)->Unit(benchmark::kMillisecond);
static void BM_CvodeBdfSpgmr(benchmark::State& s) { run(s, {"numerics.integrator=cvode", "numerics.method=bdf"}); }
static void BM_CvodeBdfJacobi(benchmark::State& s) {
  run(s, {"numerics.integrator=cvode", "numerics.method=bdf", "numerics.precond=jacobi"});
}
static void BM_PlainEuler1ms(benchmark::State& s) {
  run(s, {"numerics.integrator=euler", "numerics.euler_scheme=plain", "numerics.dt=0.001"});
}

BENCHMARK(BM_PublishedStepper)->Unit(benchmark::kMillisecond)->MinTime(1.0);
BENCHMARK(BM_CvodeAdams)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CvodeBdfSpgmr)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_CvodeBdfJacobi)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PlainEuler1ms)->Unit(benchmark::kMillisecond);
