// The registration table of the bodies (registry.hpp).
#include "body/registry.hpp"

namespace revreplay::body {

// One line per body, X(name): the choice `name` of body.model, implemented by
// `const Kind& name_body()` in name_body.cpp. The order is that of the choice; the first is the
// default.
#define REVREPLAY_BODIES(X) \
  X(ode)                    \
  X(kinematic)

using Registered = Kind;
#define REVREPLAY_ENTRY_FN(name) name##_body
REVREPLAY_BODIES(REVREPLAY_DECLARE_ENTRY)

REVREPLAY_DEFINE_REGISTRY("body.model", REVREPLAY_BODIES)

std::unique_ptr<Body> make_body(const std::string& name, const BodyConfig& cfg) {
  return registry().at(registry().index_of(name)).make(cfg);
}

}  // namespace revreplay::body
