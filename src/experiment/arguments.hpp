// The arguments of a run that both front ends take, declared once: the command line (src/cli)
// and the Python module (python/src/module.cpp, python/revreplay) read these tables, so an
// option shortcut or a range is changed in one place.
//   - shortcuts: a named option / keyword that stands for a parameter key (--tau-e on the
//     command line, tau_e= in Python, for learn.tau_e);
//   - ranges: the integers of a run (trials, experiments, threads, seed) and activity_dt.
#pragma once

#include <cstdint>
#include <limits>
#include <string>

#include "common/threads.hpp"

namespace revreplay::experiment {

struct Shortcut {
  const char* option;  // the command line's spelling, without "--"; Python's keyword has '_' for '-'
  const char* key;     // the parameter key
  const char* help;
};

// Every command that takes model options (trace, run, sweep, accuracy, ...) has these.
inline constexpr Shortcut kShortcuts[] = {
    {"replay", "replay.enabled", "replay on|off (which replay: --set replay.mechanism=reverse|forward|shuffled|none)"},
    {"tau-e", "learn.tau_e", "eligibility trace time constant tau_e (s)"},
    {"eta", "learn.eta", "learning rate eta"},
    {"integrator", "numerics.integrator", "cvode|euler"},
    {"method", "numerics.method", "CVODE method adams|bdf"},
    {"precond", "numerics.precond", "BDF/SPGMR preconditioner none|jacobi"},
    {"dt", "numerics.dt", "Euler step (s)"},
    {"rtol", "numerics.rtol", "CVODE relative tolerance"},
    {"atol", "numerics.atol", "CVODE absolute tolerance"},
};
// The closed loop's commands (`run`; Python's run, MazeEnv and params) also name the body.
inline constexpr Shortcut kBodyShortcut = {"body", "body.model", "robot body: ode|kinematic (body.model)"};

// An integer argument's range, inclusive. `name` is Python's keyword; the command line's option
// is "--" + name with '-' for '_'.
struct IntRange {
  const char* name;
  long long lo;
  unsigned long long hi;
};
inline constexpr IntRange kTrialsRange{"trials", 1, 100000};
inline constexpr IntRange kExperimentsRange{"experiments", 1, 10000000};
inline constexpr IntRange kThreadsRange{"threads", 1, kMaxThreads};
// (The manifest stores the seed as a JSON integer, a signed 64-bit number: no wrap-around.)
inline constexpr IntRange kSeedRange{"seed", 0, std::uint64_t(std::numeric_limits<std::int64_t>::max())};
inline constexpr IntRange kIntRanges[] = {kTrialsRange, kExperimentsRange, kThreadsRange, kSeedRange};

struct RealRange {
  const char* name;
  double lo, hi;  // inclusive
  const char* unit;
};
inline constexpr RealRange kActivityDtRange{"activity_dt", 1e-4, 60, "s"};

// InputError "<spelled> <v> must be in [lo, hi]" unless v is in the range.
void check(const IntRange& r, long long v, const std::string& spelled);
// That message, for a value given as text (the Python module's integers have any size).
std::string out_of_range(const IntRange& r, const std::string& value, const std::string& spelled);
// InputError "<spelled> <v> must be in [lo, hi] <unit>" unless v is in the range (NaN is not).
void check(const RealRange& r, double v, const std::string& spelled);

}  // namespace revreplay::experiment
