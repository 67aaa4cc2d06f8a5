// Helpers shared by the benchmarks: a trace sink that keeps nothing, the validation
// trajectories they drive the network along, and a trace benchmark's network and spec.
#pragma once

#include <string>
#include <vector>

#include "io/config.hpp"
#include "io/csv.hpp"
#include "model/network.hpp"
#include "sim/trace.hpp"

namespace revreplay::bench {

// Discards every sample, event and snapshot: a benchmark measures the simulation, not the output.
struct NullSink final : sim::TraceSink {
  void sample(const sim::TraceSample&) override {}
  void event(double, const std::string&) override {}
  void snapshot(std::size_t, double, const double*, const double*) override {}
};

// validation/trajectories/NAME.csv, read once per process.
inline std::vector<sim::TrajectoryRow> trajectory(const std::string& name) {
  return io::read_trajectory(std::string(REVREPLAY_SOURCE_DIR) + "/validation/trajectories/" + name + ".csv");
}

// What a trace benchmark runs: the reference preset with `overrides`, its network and initial
// weights (seed 1), and a spec that records nothing (the integration is measured, not the recording).
struct TraceBench {
  explicit TraceBench(const std::vector<std::string>& overrides)
      : net(io::resolve("reference", overrides).params), W0(sim::random_weights(net, 1)) {
    spec.sample_dt = 1000.0;
  }
  sim::TraceResult run(const std::vector<sim::TrajectoryRow>& rows) {
    return sim::run_trace(net, rows, W0.data(), spec, sink);
  }
  // Values integrated on average (the active set's mean size; the full state without one).
  double mean_state(const sim::TraceResult& r) const {
    return r.stats.seconds > 0 ? r.stats.state_seconds / r.stats.seconds : double(net.size());
  }
  model::Network net;
  std::vector<double> W0;
  NullSink sink;
  sim::TraceSpec spec;
};

}  // namespace revreplay::bench
