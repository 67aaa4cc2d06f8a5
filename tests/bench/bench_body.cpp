// Cost and accuracy of the two bodies. Each benchmark drives a body with the random-walk
// controller of the acceptance tests (forward 0.2 m/s, heading controller towards a random
// target renewed every 0.5 s, back up and turn when the sonar reads < 0.03 m) at a 10 ms control
// step, and reports
//   sim_s_per_wall_s  simulated seconds per wall-clock second
//   wall_s_per_sim_s  wall-clock time per simulated second (the inverse)
//   speed_rel_err     |measured / commanded - 1| for v = 0.2 m/s straight (3 s after 0.5 s)
//   turn_rel_err      same for the turn rate at v = 0.2 m/s, omega = 1 rad/s
//   spin_rel_err      same for the turn rate at v = 0, omega = 2 rad/s
//   sonar_max_err_m   max |sonar() - sonar_range(pose())| over 60 s of random walk
// The argument is physics_dt in ms (ignored by the kinematic body). Run e.g.
//   revreplay_bench --benchmark_filter=Body
#include <benchmark/benchmark.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <numbers>
#include <random>

#include "body/arena.hpp"
#include "body/body.hpp"
#include "body/registry.hpp"
#include "../unit/body_random_walk.hpp"

namespace revreplay::body {
namespace {

constexpr double kControlDt = 0.01;

using testing::RandomWalk;

std::unique_ptr<Body> make(bool ode, const BodyConfig& cfg) {
  return ode ? make_body("ode", cfg) : make_body("kinematic", cfg);
}

double speed_error(bool ode, const BodyConfig& cfg) {
  auto b = make(ode, cfg);
  b->reset(Pose{-0.7, 0, 0});
  b->command(0.2, 0.0);
  b->step(0.5);
  const Pose p0 = b->pose();
  for (int i = 0; i < 300; ++i) b->step(kControlDt);
  const Pose p1 = b->pose();
  return std::abs(std::hypot(p1.x - p0.x, p1.y - p0.y) / 3.0 / 0.2 - 1.0);
}

double turn_error(bool ode, const BodyConfig& cfg, double v, double w) {
  auto b = make(ode, cfg);
  b->reset(Pose{0, 0, 0});
  b->command(v, w);
  b->step(0.5);
  double last = b->pose().theta, total = 0;
  for (int i = 0; i < 300; ++i) {
    b->step(kControlDt);
    total += wrap_pi(b->pose().theta - last);
    last = b->pose().theta;
  }
  return std::abs(total / 3.0 / w - 1.0);
}

double sonar_error(bool ode, const BodyConfig& cfg) {
  auto b = make(ode, cfg);
  b->reset(Pose{0, 0, 0});
  RandomWalk ctl(5);
  double worst = 0;
  for (int i = 0; i < 6000; ++i) {
    ctl.control(*b);
    b->step(kControlDt);
    const double expect = sonar_range(b->pose(), cfg.arena_radius, cfg.sonar_offset, cfg.sonar_max);
    worst = std::max(worst, std::abs(b->sonar() - expect));
  }
  return worst;
}

void BM_BodyRandomWalk(benchmark::State& state, bool ode) {
  BodyConfig cfg;
  cfg.physics_dt = static_cast<double>(state.range(0)) * 1e-3;
  auto b = make(ode, cfg);
  b->reset(Pose{0, 0, 0});
  RandomWalk ctl(1);
  constexpr int kStepsPerIteration = 1000;  // 10 simulated seconds
  double simulated = 0;
  for (auto _ : state) {
    for (int i = 0; i < kStepsPerIteration; ++i) {
      ctl.control(*b);
      b->step(kControlDt);
    }
    simulated += kStepsPerIteration * kControlDt;
    benchmark::DoNotOptimize(b->pose());
  }
  using C = benchmark::Counter;
  state.counters["sim_s_per_wall_s"] = C(simulated, C::kIsRate);
  state.counters["wall_s_per_sim_s"] = C(simulated, C::kIsRate | C::kInvert);
  state.counters["speed_rel_err"] = speed_error(ode, cfg);
  state.counters["turn_rel_err"] = turn_error(ode, cfg, 0.2, 1.0);
  state.counters["spin_rel_err"] = turn_error(ode, cfg, 0.0, 2.0);
  state.counters["sonar_max_err_m"] = sonar_error(ode, cfg);
}

BENCHMARK_CAPTURE(BM_BodyRandomWalk, kinematic, false)
    ->ArgName("physics_dt_ms")
    ->Arg(10)
    ->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(BM_BodyRandomWalk, ode, true)
    ->ArgName("physics_dt_ms")
    ->Arg(2)
    ->Arg(5)
    ->Arg(10)
    ->Unit(benchmark::kMillisecond);

// Several ODE worlds stepping concurrently (as the experiments do): per-thread throughput.
void BM_BodyOdeConcurrent(benchmark::State& state) {
  BodyConfig cfg;
  auto b = make_body("ode", cfg);
  b->reset(Pose{0, 0, 0});
  RandomWalk ctl(static_cast<unsigned>(state.thread_index()) + 1);
  double simulated = 0;
  for (auto _ : state) {
    for (int i = 0; i < 1000; ++i) {
      ctl.control(*b);
      b->step(kControlDt);
    }
    simulated += 10.0;
  }
  state.counters["sim_s_per_wall_s"] = benchmark::Counter(simulated, benchmark::Counter::kIsRate);
}
BENCHMARK(BM_BodyOdeConcurrent)->ThreadRange(1, 2)->UseRealTime()->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace revreplay::body
