// A cooperative stop (SIGINT/SIGTERM in the command line, KeyboardInterrupt in the Python module,
// a test): a flag that every long loop polls, so that a stop is honoured within well under 0.1 s
// of wall time wherever the time goes - the drivers between their steps (sim/loop.hpp,
// sim/trace.cpp), the engines' right-hand sides inside one long integration (sim/engine.hpp), a
// body between its physics substeps (body/body.hpp, BodyConfig::stop). A poll deep inside a
// step throws Stopped; the driver catches it and returns its result marked interrupted (nothing
// of an unfinished experiment or trace is kept).
#pragma once

#include <atomic>
#include <stdexcept>

namespace revreplay {

struct Stopped : std::runtime_error {
  Stopped() : std::runtime_error("stopped") {}
};

inline bool stop_requested(const std::atomic<bool>* stop) { return stop && stop->load(std::memory_order_relaxed); }

// Throws Stopped when the flag is set (a relaxed load: cheap enough for every right-hand side).
inline void poll_stop(const std::atomic<bool>* stop) {
  if (stop_requested(stop)) throw Stopped();
}

}  // namespace revreplay
