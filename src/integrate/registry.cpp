// The registration table of the integrators (registry.hpp).
#include "integrate/registry.hpp"

namespace revreplay::integrate {

// One line per integrator, X(name): the choice `name` of numerics.integrator, implemented by
// `const Kind& name_integrator()` in name_integrator.cpp. The order is that of the choice; the
// first is the default.
#define REVREPLAY_INTEGRATORS(X) \
  X(cvode)                       \
  X(euler)

using Registered = Kind;
#define REVREPLAY_ENTRY_FN(name) name##_integrator
REVREPLAY_INTEGRATORS(REVREPLAY_DECLARE_ENTRY)

REVREPLAY_DEFINE_REGISTRY("numerics.integrator", REVREPLAY_INTEGRATORS)

}  // namespace revreplay::integrate
