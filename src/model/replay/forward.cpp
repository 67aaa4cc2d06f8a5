// forward: the path replayed from its start to the goal: the field centres of the last
// replay.cells visits, oldest first (the last at the goal end), replay.cell_duration each from
// replay.delay.
#include "model/replay/mechanism.hpp"

namespace revreplay::model::replay {

namespace {

class Forward final : public Mechanism {
 public:
  std::string summary() const override {
    return "the field centres of the last replay.cells visited cells in visit order (the goal last), "
           "replay.cell_duration each from replay.delay";
  }
  void validate(const Params& p) const override { validate_sequence(p); }
  void plan(const Params& p, const Path& path, Draws*, Plan& out) const override {
    std::array<int, Path::kCapacity> cells;
    const int n = last_visits(p, path, cells);
    lay_out(p, cells.data(), n, out);
  }
};

}  // namespace

const Mechanism& forward_mechanism() {
  static const Forward m;
  return m;
}

}  // namespace revreplay::model::replay
