// The registration table of the replay mechanisms (mechanism.hpp).
#include <stdexcept>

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

#define REVREPLAY_DECLARE(name) const Mechanism& name##_mechanism();
REVREPLAY_REPLAY_MECHANISMS(REVREPLAY_DECLARE)
#undef REVREPLAY_DECLARE

namespace {

struct Entry {
  std::string name;
  const Mechanism& (*get)();
};

const std::vector<Entry>& registry() {
#define REVREPLAY_ENTRY(name) Entry{#name, &name##_mechanism},
  static const std::vector<Entry> table{REVREPLAY_REPLAY_MECHANISMS(REVREPLAY_ENTRY)};
#undef REVREPLAY_ENTRY
  return table;
}

}  // namespace

#undef REVREPLAY_REPLAY_MECHANISMS

const std::vector<std::string>& names() {
  static const std::vector<std::string> out = [] {
    std::vector<std::string> v;
    for (const Entry& e : registry()) v.push_back(e.name);
    return v;
  }();
  return out;
}

const Mechanism& mechanism(const Params& p) {
  const std::vector<Entry>& r = registry();
  if (p.replay_mechanism < 0 || std::size_t(p.replay_mechanism) >= r.size())
    throw std::logic_error("replay.mechanism index " + std::to_string(p.replay_mechanism) + " is not registered");
  return r[std::size_t(p.replay_mechanism)].get();
}

bool replay_on(const Params& p) { return p.replay && mechanism(p).replays(); }

std::string documentation() {
  std::string doc = "what the place cells receive during the reward period when replay.enabled (model/replay/):";
  const char* sep = " ";
  for (const Entry& e : registry()) {
    doc += sep + e.name + " = " + e.get().summary();
    sep = "; ";
  }
  return doc;
}

}  // namespace revreplay::model::replay
