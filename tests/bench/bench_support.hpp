// Helpers shared by the benchmarks: a trace sink that keeps nothing, and the validation
// trajectories they drive the network along.
#pragma once

#include <string>
#include <vector>

#include "io/csv.hpp"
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

}  // namespace revreplay::bench
