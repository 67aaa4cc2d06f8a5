// Event-timed replay analysis. Each replay event (a goal visit with replay on) is traced with
// CVODE at 1 ms resolution and measured:
//   onset latency      first time after the injection onset that a replayed (not directly
//                      injected) cell exceeds 1 Hz
//   sequence           Spearman rank correlation of the replayed cells' peak times against
//                      their visit times (reverse replay: near -1); fraction of the strongly
//                      visited cells that replay
//   speed, compression replayed path length (arc length between the first- and last-visited
//                      replayed cells) over the replay's peak-time span; compression = visit-time
//                      span / replay span
//   duration           span of the replayed cells' peak times
// Sources: straight paths of several lengths into the goal; the goal visits of a prescribed
// winding path; paths of closed-loop trials (traced on a fresh network).
//
// run_replay_study is the whole `revreplay replay-analysis` study: every source under every
// condition (global inhibition off/on, each tau_e, each psi_max), the timing of replay on the
// continuous model against the published 10 ms stepper, and the goal-entry error of a 10 ms
// grid on closed-loop trials.
#pragma once

#include <atomic>
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "model/params.hpp"
#include "sim/replay_analysis.hpp"
#include "sim/trace.hpp"

namespace revreplay::experiment {

struct ReplayEvent {
  std::string source;
  std::string condition;
  double path_length = 0;   // m of path before the goal
  int visited = 0, replayed = 0;
  double fraction = 0, rank_correlation = 0, onset_latency = 0, duration = 0;
  double replay_speed = 0, compression = 0, mean_peak_rate = 0;
};

// A straight path at 0.2 m/s of length L (m) ending where it enters the goal square from below
// at angle `heading` (rad), then `reward_s` of reward rows (robot stopped).
std::vector<sim::TrajectoryRow> straight_path(const model::Params& p, double length, double heading, double reward_s);

// Trace rows (CVODE, 1 ms samples) and analyse every reward period in them. `rates` (optional)
// receives the recorded rates.
std::vector<ReplayEvent> analyse_path(const model::Params& p, const std::vector<sim::TrajectoryRow>& rows,
                                      const std::string& source, const std::string& condition, std::uint64_t seed,
                                      sim::RateSeries* rates = nullptr);

struct ReplayStudySpec {
  std::string inhibition = "both";  // global-inhibition conditions: "on", "off" or "both"
  std::vector<double> lengths;      // straight path lengths (m)
  std::vector<double> tau_es;       // eligibility time constants, one condition each (s)
  std::vector<double> psi_maxes;    // intrinsic plasticity ceilings, one condition each
  // Prescribed paths with goal visits: (source name, rows).
  std::vector<std::pair<std::string, std::vector<sim::TrajectoryRow>>> paths;
  int runs = 0;                     // closed-loop experiments (5 trials each) whose trial paths are analysed
  std::uint64_t seed = 1;
  const std::atomic<bool>* stop = nullptr;  // polled between analyses; when set, Interrupted is thrown
};

// One timing comparison: an event time on the continuous model (`exact`) against a 10 ms grid
// (`grid`: the published stepper, or the first grid point after a goal entry).
struct ReplayTiming {
  std::string source, kind;  // kind: replay_duration, onset_latency, goal_entry
  int cell = -1;
  double exact = 0, grid = 0, error = 0;  // s; error = grid - exact
};

// The rates of the reward period of the longest straight path (from 0.8 s after its onset).
struct ReplayRaster {
  std::string condition;  // inhibition_off, inhibition_on
  sim::RateSeries rates;
};

struct ReplayStudyResult {
  std::vector<ReplayEvent> events;
  std::vector<ReplayTiming> timing;
  std::vector<ReplayRaster> rasters;
};

// The study on base parameters `p` (replay on, CVODE unless a part says otherwise).
ReplayStudyResult run_replay_study(const model::Params& p, const ReplayStudySpec& spec);

}  // namespace revreplay::experiment
