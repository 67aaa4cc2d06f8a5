// The registration table of the replay mechanisms (mechanism.hpp).
#include "common/registry.hpp"
#include "model/replay/mechanism.hpp"

namespace revreplay::model::replay {

// One line per mechanism, X(name): the choice `name` of replay.mechanism, implemented by
// `const Mechanism& name_mechanism()` in name.cpp. The order is that of the choice; the first
// is the default.
#define REVREPLAY_REPLAY_MECHANISMS(X) \
  X(reverse)                           \
  X(forward)                           \
  X(shuffled)                          \
  X(none)

using Registered = Mechanism;
#define REVREPLAY_ENTRY_FN(name) name##_mechanism
REVREPLAY_REPLAY_MECHANISMS(REVREPLAY_DECLARE_ENTRY)

namespace {
REVREPLAY_DEFINE_REGISTRY("replay.mechanism", REVREPLAY_REPLAY_MECHANISMS)
}  // namespace

const std::vector<std::string>& names() { return registry().names(); }

const Mechanism& mechanism(const Params& p) { return registry().at(p.replay_mechanism); }

bool replay_on(const Params& p) { return p.replay && mechanism(p).replays(); }

std::string documentation() {
  return registry().documentation(
      "what the place cells receive during the reward period when replay.enabled (model/replay/):", " = ");
}

}  // namespace revreplay::model::replay
