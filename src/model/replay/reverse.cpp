// reverse (the paper's): the place input of the last exploration pose, injected for
// replay.duration from replay.delay; the reverse sweep along the path emerges from psi and the
// recurrent input (docs/model.md "Replay mechanisms").
#include "common/errors.hpp"
#include "model/replay/mechanism.hpp"

namespace revreplay::model::replay {

namespace {

class Reverse final : public Mechanism {
 public:
  std::string summary() const override {
    return "the place input of the last exploration pose during [replay.delay, replay.delay + replay.duration) "
           "(the paper's; the reverse sweep emerges from psi and the recurrent input)";
  }
  void validate(const Params& p) const override {
    if (p.replay_delay + p.replay_duration > p.reward_duration)
      throw InputError("inconsistent parameters: replay.delay + replay.duration must end within reward.goal_duration");
  }
  void plan(const Params& p, const Path&, Draws*, Plan& out) const override {
    out.add(p.replay_delay, p.replay_duration, kOnsetPose);
  }
};

}  // namespace

const Mechanism& reverse_mechanism() {
  static const Reverse m;
  return m;
}

}  // namespace revreplay::model::replay
