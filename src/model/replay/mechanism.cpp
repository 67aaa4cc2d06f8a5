#include "model/replay/mechanism.hpp"

#include <algorithm>
#include <charconv>
#include <stdexcept>

#include "common/errors.hpp"

namespace revreplay::model::replay {

namespace {
std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

// The end of the laid-out sequence, accumulated as lay_out does.
double sequence_end(const Params& p) {
  double t = p.replay_delay;
  for (int i = 0; i < p.replay_cells; ++i) t += p.replay_cell_duration;
  return t;
}
}  // namespace

void Plan::add(double start, double length, int cell) {
  if (n_ == kCapacity) throw std::logic_error("replay plan: more than " + std::to_string(kCapacity) + " segments");
  if (n_ > 0 && start < seg_[std::size_t(n_ - 1)].start + seg_[std::size_t(n_ - 1)].length)
    throw std::logic_error("replay plan: a segment at " + num(start) + " s overlaps the previous one");
  seg_[std::size_t(n_++)] = {start, length, cell};
}

int last_visits(const Params& p, const Path& path, std::array<int, Path::kCapacity>& cells) {
  const int n = std::min(p.replay_cells, path.size());
  for (int i = 0; i < n; ++i) cells[std::size_t(i)] = path[path.size() - n + i];
  return n;
}

void lay_out(const Params& p, const int* cells, int n, Plan& out) {
  double t = p.replay_delay;
  for (int i = 0; i < n; ++i) {
    out.add(t, p.replay_cell_duration, cells[i]);
    t += p.replay_cell_duration;
  }
}

void validate_sequence(const Params& p) {
  const std::string which = "replay.mechanism = " + names()[std::size_t(p.replay_mechanism)];
  if (sequence_end(p) > p.reward_duration + 1e-9)  // (round-off of the sum)
    throw InputError("inconsistent parameters: " + which + ": replay.delay + replay.cells x replay.cell_duration (" +
                     num(p.replay_delay) + " + " + std::to_string(p.replay_cells) + " x " + num(p.replay_cell_duration) +
                     " s) must end within reward.goal_duration (" + num(p.reward_duration) + " s)");
  if (published_loop(p) && p.replay_cell_duration < p.dt)
    throw InputError("inconsistent parameters: " + which + ": replay.cell_duration (" + num(p.replay_cell_duration) +
                     " s) is shorter than numerics.dt (" + num(p.dt) +
                     " s): the published loop would skip cells (use at least one iteration per cell)");
}

}  // namespace revreplay::model::replay
