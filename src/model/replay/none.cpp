// none: the non-replay model. No injection, and the reward period is that of
// replay.enabled = false (Mechanism::replays), so results equal it bit for bit.
#include "model/replay/mechanism.hpp"

namespace revreplay::model::replay {

namespace {

class None final : public Mechanism {
 public:
  std::string summary() const override { return "no injection: the non-replay model, identical to replay.enabled = false"; }
  bool replays() const override { return false; }
  void plan(const Params&, const Path&, Draws*, Plan&) const override {}
};

}  // namespace

const Mechanism& none_mechanism() {
  static const None m;
  return m;
}

}  // namespace revreplay::model::replay
