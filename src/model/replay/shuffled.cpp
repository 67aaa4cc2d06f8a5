// shuffled: a control with the content and tempo of forward replay but no order: the same
// visited cells in a uniformly random order (Fisher-Yates on the engine's seeded stream).
#include <algorithm>
#include <stdexcept>
#include <utility>

#include "model/replay/mechanism.hpp"

namespace revreplay::model::replay {

namespace {

class Shuffled final : public Mechanism {
 public:
  std::string summary() const override {
    return "the cells of forward in a random order (a seeded stream of their own), the same tempo";
  }
  void validate(const Params& p) const override { validate_sequence(p); }
  void plan(const Params& p, const Path& path, Draws* draws, Plan& out) const override {
    if (!draws) throw std::logic_error("replay.mechanism = shuffled: the engine was given no random stream");
    std::array<int, Path::kCapacity> cells;
    const int n = last_visits(p, path, cells);
    for (int i = n - 1; i > 0; --i) {
      const int j = std::min(i, int(draws->uniform() * double(i + 1)));
      std::swap(cells[std::size_t(i)], cells[std::size_t(j)]);
    }
    lay_out(p, cells.data(), n, out);
  }
};

}  // namespace

const Mechanism& shuffled_mechanism() {
  static const Shuffled m;
  return m;
}

}  // namespace revreplay::model::replay
