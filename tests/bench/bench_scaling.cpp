// How the cost grows with the network (issue 24 item 4; docs/numerics.md, "How the cost grows
// with the network"): CPU seconds per simulated second against the number of place cells
// N = 100, 400, 1600, 6400 (place.grid_n = 10, 20, 40, 80 at constant field density:
// arena.radius = grid_n / 10 m, so the geometry rule keeps the default spacing and width and the
// same cells fire at any pose) and against the action cells A = 72, 144, 288 at N = 100, for
//   published  the published 10 ms loop (numerics.integrator = euler),
//   euler      plain Euler on the continuous model, full state, numerics.dt = 0.01 s,
//   cvode      CVODE (Adams, default rtol) on the active set,
// in exploration and in the reward period separately (counters cpu_s_per_sim_s_explore and
// cpu_s_per_sim_s_reward, from the trace's per-phase CPU clocks), on
// validation/trajectories/straight_goal.csv: 6.6 s of exploration from (-0.6, -0.3), then a goal
// visit (2 s of reward with the replay injection). The path stays in the central metre, so in
// the larger arenas only the cells near it ever fire.
//   revreplay_bench --benchmark_filter=Scaling --benchmark_format=json > scaling.json
//   /usr/bin/python3 scripts/scaling.py scaling.json
#include <benchmark/benchmark.h>

#include <ctime>
#include <string>
#include <vector>

#include "io/config.hpp"
#include "io/csv.hpp"
#include "model/network.hpp"
#include "sim/trace.hpp"
#include "bench_support.hpp"

using namespace revreplay;

namespace {

double thread_cpu() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return double(ts.tv_sec) + 1e-9 * double(ts.tv_nsec);
}

const std::vector<sim::TrajectoryRow>& path() {
  static const auto rows = bench::trajectory("straight_goal");
  return rows;
}

struct Engine {
  const char* name;
  std::vector<std::string> overrides;
};
const Engine kEngines[] = {
    {"published", {"numerics.integrator=euler"}},
    {"euler", {"numerics.integrator=euler", "numerics.euler_scheme=plain"}},
    {"cvode", {"numerics.integrator=cvode", "numerics.method=adams"}},
};

void run(benchmark::State& state, const Engine& eng, int grid, int actions) {
  std::vector<std::string> ov = eng.overrides;
  ov.push_back("place.grid_n=" + std::to_string(grid));
  ov.push_back("action.count=" + std::to_string(actions));
  ov.push_back("arena.radius=" + std::to_string(grid / 10.0));  // constant field density
  bench::TraceBench b(ov);
  const model::Network& net = b.net;
  double es = 0, rs = 0, ec = 0, rc = 0, state_size = 0, whole = 0;
  long steps = 0;
  for (auto _ : state) {
    const double c0 = thread_cpu();
    const sim::TraceResult r = b.run(path());
    whole += thread_cpu() - c0;
    es += r.explore_seconds;
    rs += r.reward_seconds;
    ec += r.explore_cpu;
    rc += r.reward_cpu;
    steps += r.stats.steps;
    state_size = b.mean_state(r);
    benchmark::DoNotOptimize(r.W_final.data());
  }
  state.counters["N"] = net.n_place();
  state.counters["A"] = net.n_action();
  state.counters["cpu_s_per_sim_s"] = (ec + rc) / (es + rs);
  state.counters["cpu_s_per_sim_s_explore"] = ec / es;
  state.counters["cpu_s_per_sim_s_reward"] = rc / rs;
  // The whole trace: the integration plus building the engine (its full-size arrays, CVODE's
  // vectors) and the transitions at the phase changes (the tag, the resets: A x N each).
  state.counters["cpu_s_per_sim_s_whole"] = whole / (es + rs);
  state.counters["steps_per_sim_s"] = double(steps) / (es + rs);
  state.counters["mean_state"] = state_size;  // values integrated (the active set's mean size)
  state.counters["full_state"] = net.size();
}

// Iterations sized so that the whole set runs in well under a minute on one core: the largest
// networks twice, the smaller for 0.5 s. (The counters time the integration only, as the
// trace's phase clocks do: building the engine - its full-size arrays, CVODE's vectors - and the
// transitions at the phase changes are outside them.)
void add(const Engine& eng, int grid, int actions, const char* series) {
  const std::string name = std::string("BM_Scaling/") + series + "/" + eng.name + "/N:" + std::to_string(grid * grid) +
                           "/A:" + std::to_string(actions);
  auto* b = benchmark::RegisterBenchmark(name.c_str(), [&eng, grid, actions](benchmark::State& s) { run(s, eng, grid, actions); });
  b->Unit(benchmark::kMillisecond);
  if (grid * grid * actions >= 1600 * 72) b->Iterations(2);
  else b->MinTime(0.5);
}

const int kRegistered = [] {
  for (const Engine& eng : kEngines) {
    for (int grid : {10, 20, 40, 80}) add(eng, grid, 72, "place");
    for (int actions : {144, 288}) add(eng, 10, actions, "action");
  }
  return 0;
}();

}  // namespace
