// `revreplay trace`: the network driven along a prescribed trajectory, without a robot.
//
// Rows (t, x, y, theta, reward). The task protocol (sim/protocol.hpp) is applied from the reward
// column as in the closed loop, through Protocol::on_signal on both engines: the first row of a
// run of +1 rows is the arrival (tag frozen, the replay plan's injections when replay is on,
// reset after reward.goal_duration; a run that outlasts the reset starts a new reward period);
// the first row of a run of -1 rows triggers the wall procedure.
//   Published engine (integrator euler, scheme published): row n is iteration n; a +1 row is a
//   reward iteration (the counter counts +1 rows), a 0 row an exploration iteration.
//   CVODE / plain Euler: the pose is the C^1 Hermite interpolant of the rows, the reward is
//   piecewise constant (row k's value on [t_k, t_{k+1})), and every switch happens at its exact time.
//   A pose jump between two rows (a new start: more than twice what the body can move in the
//   interval, body.max_wheel_speed and its turn rate) cuts the interpolant: the pose jumps at
//   the later row's time, where the integrator stops and restarts once.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <vector>

#include "integrate/integrator.hpp"
#include "model/network.hpp"
#include "sim/engine.hpp"
#include "sim/pose_source.hpp"

namespace revreplay::sim {

class Rng;

struct TrajectoryRow {
  double t = 0, x = 0, y = 0, theta = 0;
  int reward = 0;
};

// A sample is the engine's observation (sim/engine.hpp) at the sample time.
using TraceSample = Observation;

class TraceSink {
 public:
  virtual ~TraceSink() = default;
  virtual void sample(const TraceSample& s) = 0;
  virtual void event(double t, const std::string& name) = 0;
  // Weights and eligibility (column-major A x N) at the last sample <= snapshot time k.
  virtual void snapshot(std::size_t k, double t, const double* W, const double* e) = 0;
};

struct TraceSpec {
  double sample_dt = 0.01;
  std::vector<double> snapshot_times;
  std::uint64_t seed = 1;  // decisions (learn.exploration_y = sample), shuffled replay
  const std::atomic<bool>* stop = nullptr;  // polled: when set, run_trace returns interrupted
};

struct TraceResult {
  std::vector<double> W_final, e_final;  // column-major A x N
  integrate::Stats stats;
  std::string integrator;
  long samples = 0;
  double explore_seconds = 0;  // simulated time in exploration / in reward periods (and walls)
  double reward_seconds = 0;
  double explore_wall = 0;     // wall-clock seconds spent on each
  double reward_wall = 0;
  double explore_cpu = 0;      // CPU seconds of the tracing thread spent on each
  double reward_cpu = 0;
  long reward_steps = 0;       // continuous engines: integrator steps in reward periods (and walls)
  long reward_resets = 0;      // continuous engines: integrator restarts in reward periods (and walls)
  long pose_jumps = 0;         // continuous engines: pose jumps (restarts) in the trajectory
  bool interrupted = false;    // spec.stop was set: the trace is incomplete
};

// The pose of a trajectory as the continuous engines see it, cut at its pose jumps.
struct TrajectoryPath {
  HermitePath path;
  std::vector<std::size_t> jumps;  // row indices k: the pose jumps between rows k-1 and k
};
TrajectoryPath trajectory_path(const model::Params& p, const std::vector<TrajectoryRow>& rows);

TraceResult run_trace(const model::Network& net, const std::vector<TrajectoryRow>& rows, const double* W0,
                      const TraceSpec& spec, TraceSink& sink);

// The published stepper reads row n as iteration n (numerics.dt apart). off_grid_row: the first
// row k whose interval from row k - 1 is not dt (to 1e-6 of dt), or 0 if every one is.
// resample_rows: the rows it sees at step dt: the pose interpolant on the dt grid, each row's
// reward; a goal visit keeps reward +1 until the stepper's own reset (its counter t_r is
// accumulated by adding dt, so at some dt it passes reward.goal_duration one row late), as the
// published loop keeps the robot at the goal until then; otherwise the stepper would see the
// visit end before its reset and skip the reset.
std::size_t off_grid_row(const std::vector<TrajectoryRow>& rows, double dt);
std::vector<TrajectoryRow> resample_rows(const std::vector<TrajectoryRow>& rows, const HermitePath& path, double reward_duration,
                                         double dt);

// Initial weights drawn from a seed: U[0, 1) (row-major draw order), then the preset's
// normalisation (l2_clip: unit L2 columns; l1_initial: columns divided by their sum).
std::vector<double> random_weights(const model::Network& net, std::uint64_t seed);
// The same draw from a given stream (the closed loop's: streams::kWeights, sim/rng.hpp).
std::vector<double> random_weights(const model::Network& net, Rng& rng);

}  // namespace revreplay::sim
