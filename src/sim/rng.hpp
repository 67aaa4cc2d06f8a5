// Random numbers with explicit, platform-independent streams: xoshiro256** seeded by SplitMix64
// from (seed, stream ids). Uniform and normal variates are computed here (not by <random>'s
// distributions, whose algorithms differ between standard libraries), so a seed gives the same
// numbers everywhere.
#pragma once

#include <cmath>
#include <cstdint>
#include <initializer_list>
#include <numbers>

#include "model/replay/mechanism.hpp"

namespace revreplay::sim {

inline std::uint64_t splitmix64(std::uint64_t& s) {
  std::uint64_t z = (s += 0x9E3779B97F4A7C15ull);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return z ^ (z >> 31);
}

class Rng {
 public:
  // A stream identified by a seed and any number of ids (condition, experiment, purpose...).
  explicit Rng(std::uint64_t seed, std::initializer_list<std::uint64_t> ids = {}) {
    std::uint64_t h = seed;
    for (std::uint64_t id : ids) {
      std::uint64_t t = h ^ (id + 0x632BE59BD9B4E019ull);
      h = splitmix64(t);
    }
    for (auto& w : s_) w = splitmix64(h);
  }
  std::uint64_t next() {
    const std::uint64_t r = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return r;
  }
  // [0, 1)
  double uniform() { return double(next() >> 11) * 0x1.0p-53; }
  // [a, b)
  double uniform(double a, double b) { return a + (b - a) * uniform(); }
  // (a, b]
  double uniform_left_open(double a, double b) { return b - (b - a) * uniform(); }
  // Standard normal (Box-Muller, both variates used).
  double normal() {
    if (has_spare_) {
      has_spare_ = false;
      return spare_;
    }
    double u1 = 0;
    do u1 = uniform(); while (u1 <= 0.0);
    const double u2 = uniform();
    const double r = std::sqrt(-2.0 * std::log(u1));
    spare_ = r * std::sin(2 * std::numbers::pi * u2);
    has_spare_ = true;
    return r * std::cos(2 * std::numbers::pi * u2);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  std::uint64_t s_[4];
  bool has_spare_ = false;
  double spare_ = 0;
};

// Every random stream's purpose id, in one table (results depend on these numbers: never reuse
// or renumber one). A stream is Rng(seed, {ids...}):
//   experiments (run, sweep): Rng(seed, {condition, experiment index, purpose})
//     kWeights    20  shared condition  initial weights U[0, 1) (ExperimentSpec::shared_condition)
//     kStarts     21  shared condition  start poses (sim::Task::start_pose)
//     kDecisions  22  condition         decision noise and the semi-random walk
//     kReplay     23  condition         the shuffled replay's order (ReplayDraws)
//     kDisruption 24  shared condition  replay.disruption: one uniform per goal visit (so paired
//                                       conditions at different p share them)
//   traces (run_trace, random_weights(net, seed)): Rng(seed, {purpose})
//     kTraceWeights 1, kTraceDecisions 2, kTraceReplay 3, kTraceDisruption 4
namespace streams {
inline constexpr std::uint64_t kWeights = 20, kStarts = 21, kDecisions = 22, kReplay = 23, kDisruption = 24;
inline constexpr std::uint64_t kTraceWeights = 1, kTraceDecisions = 2, kTraceReplay = 3, kTraceDisruption = 4;
}  // namespace streams

// A stream of its own for the replay mechanisms (replay.mechanism = shuffled), so that their
// draws never perturb the decisions, the start poses or the weights.
class ReplayDraws final : public model::replay::Draws {
 public:
  explicit ReplayDraws(const Rng& rng) : rng_(rng) {}
  double uniform() override { return rng_.uniform(); }

 private:
  Rng rng_;
};

}  // namespace revreplay::sim
