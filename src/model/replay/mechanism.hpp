// Replay mechanisms (parameter replay.mechanism): what place input the network receives during
// the reward period. At each reward onset the protocol (sim/protocol.cpp, for both engines)
// asks the mechanism for a Plan: a short list of piecewise-constant
// injection segments [start, start + length) after the onset, each injecting the place input of
// one place-field centre, or that of the last exploration pose. The mechanism sees the Path: the
// cells the engine itself recorded from the poses it was given since its last psi/eligibility
// reset (psi is the network's own memory of that path, so this is what reverse replay can reach).
//
// Registered mechanisms (registry.cpp, docs/model.md "Replay mechanisms"):
//   reverse   the paper's: the last exploration pose's place input for replay.duration from
//             replay.delay; the reverse sweep emerges from psi and the recurrent input
//   forward   the last replay.cells visits, oldest first, replay.cell_duration each from replay.delay
//   shuffled  the same cells in a random order (the engine's seeded stream)
//   none      the non-replay model (no injection): bit-identical to replay.enabled = false
// A new mechanism is one file here defining `const Mechanism& <name>_mechanism()` and one line in
// registry.cpp's list.
#pragma once

#include <array>
#include <string>
#include <vector>

#include "model/params.hpp"

namespace revreplay::model::replay {

// The visited cells, oldest first: one entry per change of the nearest place-field centre
// (consecutive duplicates removed). Keeps the last kCapacity visits (no allocation).
class Path {
 public:
  static constexpr int kCapacity = 100;  // (the default network's cell count; independent of place.grid_n)
  void clear() { count_ = 0; }
  void visit(int cell) {
    if (count_ > 0 && back() == cell) return;
    ring_[std::size_t(count_ % kCapacity)] = cell;
    ++count_;
  }
  int size() const { return count_ < kCapacity ? int(count_) : kCapacity; }
  // The i-th oldest visit kept (0 <= i < size()).
  int operator[](int i) const { return ring_[std::size_t((count_ - size() + i) % kCapacity)]; }
  int back() const { return (*this)[size() - 1]; }

 private:
  std::array<int, kCapacity> ring_{};
  long count_ = 0;  // visits since the last clear()
};

// Segment::cell for the place input of the last exploration pose (the published injection).
inline constexpr int kOnsetPose = -1;

// One injection: from `start` to `start + length` (s after the reward onset) the place cells
// receive the place input of `cell`'s field centre, or of the last exploration pose.
struct Segment {
  double start = 0, length = 0;
  int cell = kOnsetPose;
};

// The injections of one reward period, in time order and not overlapping (no allocation).
class Plan {
 public:
  static constexpr int kCapacity = Path::kCapacity;
  void clear() { n_ = 0; }
  // Throws std::logic_error if it would overlap the previous segment or exceed kCapacity.
  void add(double start, double length, int cell);
  int size() const { return n_; }
  bool empty() const { return n_ == 0; }
  const Segment& operator[](int i) const { return seg_[std::size_t(i)]; }

 private:
  std::array<Segment, kCapacity> seg_{};
  int n_ = 0;
};

// Random numbers for a mechanism that draws: the caller's own seeded stream (sim/rng.hpp's
// ReplayDraws), so that no other random draw is perturbed. Uniform on [0, 1).
class Draws {
 public:
  virtual ~Draws() = default;
  virtual double uniform() = 0;
};

class Mechanism {
 public:
  virtual ~Mechanism() = default;
  // One line for the parameter's documentation.
  virtual std::string summary() const = 0;
  // False for the non-replay model: then the reward period is that of replay.enabled = false
  // (lambda per replay.recurrent_without_replay, no supervised rule from replay.delay).
  virtual bool replays() const { return true; }
  // Refuses parameters the mechanism cannot honour; throws InputError naming the keys.
  virtual void validate(const Params&) const {}
  // The injections of one reward period. `draws` is null when the caller has no stream.
  virtual void plan(const Params& p, const Path& path, Draws* draws, Plan& out) const = 0;
};

// The registered mechanisms, in the order of the replay.mechanism choice (the first is the default).
const std::vector<std::string>& names();
// The mechanism of `p` (replay.mechanism).
const Mechanism& mechanism(const Params& p);
// Replay is on: replay.enabled and a mechanism that replays (replay.mechanism = none is the
// non-replay model).
bool replay_on(const Params& p);
// replay.mechanism's documentation: every mechanism's summary.
std::string documentation();

// Helpers of the sequence mechanisms (forward, shuffled).
// The last min(replay.cells, path.size()) visits, oldest first, into `cells`; returns the count.
int last_visits(const Params& p, const Path& path, std::array<int, Path::kCapacity>& cells);
// One segment per cell, replay.cell_duration each, back to back from replay.delay.
void lay_out(const Params& p, const int* cells, int n, Plan& out);
// The sequence ends within reward.goal_duration; the published loop can show every cell.
void validate_sequence(const Params& p);

}  // namespace revreplay::model::replay
