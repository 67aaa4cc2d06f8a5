// The stop flag (common/stop.hpp) is honoured within a second of wall time wherever the time
// goes: inside one long integration (a trace whose two rows are 1e9 s apart, CVODE and plain
// Euler) and inside one long body step (the ODE body at body.physics_dt = 1e-9: 1e7 physics
// substeps per 10 ms control period), in the published loop and the continuous one. Before the
// flag was polled there, a SIGTERM took 60-91 s in these cases.
#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <thread>

#include "sim/closed_loop.hpp"
#include "sim/trace.hpp"
#include "test_support.hpp"

using namespace revreplay;

namespace {

constexpr double kSetAfter = 0.3;    // s of wall time before the flag is set
constexpr double kHonouredIn = 1.0;  // s of wall time within which the run must return

using Clock = std::chrono::steady_clock;

// Runs `work` while another thread sets the flag after kSetAfter; returns the wall seconds from
// the flag to work's return.
template <class Work>
double seconds_to_stop(std::atomic<bool>& stop, Work&& work) {
  Clock::time_point set_at{};
  std::thread setter([&] {
    std::this_thread::sleep_for(std::chrono::duration<double>(kSetAfter));
    set_at = Clock::now();
    stop.store(true);
  });
  work();
  const Clock::time_point done = Clock::now();
  setter.join();
  return std::chrono::duration<double>(done - set_at).count();
}

}  // namespace

class StopInALongIntegration : public ::testing::TestWithParam<std::vector<std::string>> {};

TEST_P(StopInALongIntegration, ATraceWithAHugeRowGapReturnsWithinASecond) {
  const model::Params p = test::preset("reference", GetParam());
  const model::Network net(p);
  const std::vector<double> W0 = sim::random_weights(net, 1);
  const std::vector<sim::TrajectoryRow> rows{{0.0, -0.7, 0.0, 0.0, 0}, {1e9, -0.7, 0.0, 0.0, 0}};
  std::atomic<bool> stop{false};
  sim::TraceSpec spec;
  spec.sample_dt = 1e8;  // few samples: the time is the integration's
  spec.stop = &stop;
  test::MemorySink sink;
  sim::TraceResult res;
  const double s = seconds_to_stop(stop, [&] { res = sim::run_trace(net, rows, W0.data(), spec, sink); });
  EXPECT_TRUE(res.interrupted) << "the trace finished before the flag was set: the test measured nothing";
  EXPECT_LT(s, kHonouredIn);
}

INSTANTIATE_TEST_SUITE_P(Integrators, StopInALongIntegration,
                         ::testing::Values(std::vector<std::string>{"numerics.integrator=cvode"},
                                           std::vector<std::string>{"numerics.integrator=euler", "numerics.euler_scheme=plain"}));

class StopInALongBodyStep : public ::testing::TestWithParam<std::string> {};

TEST_P(StopInALongBodyStep, AnOdeBodyAtATinyPhysicsStepReturnsWithinASecond) {
  const model::Params p = test::preset("reference", {"body.model=ode", "body.physics_dt=1e-9", "numerics.integrator=" + GetParam()});
  sim::ExperimentSpec spec;
  spec.trials = 1;
  std::atomic<bool> stop{false};
  sim::ExperimentResult res;
  const double s = seconds_to_stop(stop, [&] { res = sim::run_experiment(p, spec, nullptr, &stop); });
  EXPECT_TRUE(res.interrupted);
  EXPECT_TRUE(res.trials.empty());
  EXPECT_LT(s, kHonouredIn);
}

INSTANTIATE_TEST_SUITE_P(Loops, StopInALongBodyStep, ::testing::Values("euler", "cvode"));
