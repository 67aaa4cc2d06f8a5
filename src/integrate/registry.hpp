// Integrators (parameter numerics.integrator): each is one file,
// src/integrate/<name>_integrator.cpp, with a class implementing integrate::Integrator over an
// integrate::System and a function `const Kind& <name>_integrator()` that makes it and says
// which network engine drives it (Scope); plus one registration line, X(<name>) in
// integrate/registry.cpp's list. That makes <name> a value of numerics.integrator (its summary
// joins the parameter's documentation), and sim::make_engine (sim/engine.hpp) builds the engine
// its scope names. Registered: cvode (the default), euler.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "common/registry.hpp"
#include "integrate/integrator.hpp"

namespace revreplay::integrate {

// Which state the network engine gives the integrator (sim/engine.hpp):
//   full_state  the whole network state, projected onto its bounds after every step
//               (System::project): any integrator can do this;
//   active_set  only what moves (the place-cell block and the columns of cells that fire or are
//               about to), the rest in closed form; needs root finding (the entry, cap and clip
//               witnesses) and a System whose size changes at every reset (CVODE).
enum class Scope { full_state, active_set };

class Kind {
 public:
  virtual ~Kind() = default;
  // One line for the parameter's documentation.
  virtual std::string summary() const = 0;
  virtual std::unique_ptr<Integrator> make(System& sys, const Options& opt) const = 0;
  virtual Scope scope() const { return Scope::full_state; }
  // Whether numerics.euler_scheme = published replaces it by the published 10 ms stepper
  // (model/published_stepper.hpp): the fixed-step integrator whose step the published loop is.
  virtual bool published_scheme() const { return false; }
  // Whether it steps by numerics.dt (which model::validate then checks against the protocol's clock).
  virtual bool fixed_step() const { return false; }
};

// The registered entries in the order of the numerics.integrator choice (the first is the default):
// names(), at(model::Params::integrator), index_of(name), documentation(head, between).
const Registry<Kind>& registry();
// The parameter's documentation: every entry with its summary.
inline std::string documentation() { return registry().documentation("the integrator (integrate/):", ", "); }

}  // namespace revreplay::integrate
