// The accuracy study: on a prescribed trajectory, a converged CVODE reference (rtol 1e-10,
// confirmed by rtol 1e-11), then the error of plain Euler and of the published stepper at a
// range of dt, and of CVODE at a range of rtol, per state block (I, x, D, F, psi, e, W) at
// comparison times over the whole trajectory (0.1 s before every wall hit, goal arrival and pose
// jump; 1.0, 1.5 and 1.9 s into every reward period; 0.5 s after every jump; the middle of every
// stretch longer than 4 s without events; 0.1 s before the end), and in the weight change of
// every reward period.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "model/params.hpp"
#include "sim/trace.hpp"

namespace revreplay::experiment {

struct AccuracyRow {
  std::string method;  // "reference", "cvode", "euler_plain", "euler_published"
  double value = 0;    // rtol or dt
  double wall_seconds = 0;
  long steps = 0, rhs_evals = 0;
  // Error against the reference: the largest L2 distance over the comparison times divided by
  // the block's largest reference norm over those times.
  double err[7] = {};  // I, x, D, F, psi, e, W
  double err_dW = 0;   // weight change over a reward period (the largest over the periods)
};

struct AccuracyResult {
  std::vector<double> times;  // comparison times (s): around every event, and inside long stretches
  std::vector<double> reward_onsets, wall_onsets, pose_jumps;  // the trajectory's events (s)
  std::vector<AccuracyRow> rows;
  double reference_vs_tighter = 0;  // max block error of rtol 1e-10 against rtol 1e-11
  double euler_order = 0;           // fitted slope of log err vs log dt (plain Euler, all blocks' max, dt <= 0.005)
  double published_order = 0;
  std::vector<double> dts, rtols;
};

struct AccuracySpec {
  std::vector<double> dts = {0.02, 0.01, 0.005, 0.002, 0.001, 0.0005, 0.0001};
  std::vector<double> rtols = {1e-3, 1e-4, 1e-5, 1e-6, 1e-7, 1e-8, 1e-9};
  double ref_rtol = 1e-10, check_rtol = 1e-11;
  std::uint64_t seed = 1;
  const std::atomic<bool>* stop = nullptr;  // polled; when set the study stops (the result is incomplete)
};

extern const char* const kBlockNames[7];

AccuracyResult run_accuracy(const model::Params& p, const std::vector<sim::TrajectoryRow>& rows,
                            const AccuracySpec& spec, bool progress);

}  // namespace revreplay::experiment
