// Bodies (parameter body.model): each is one file, src/body/<name>_body.cpp, with a class
// implementing body::Body and a function `const Kind& <name>_body()` that makes it and states
// its speed bounds; plus one registration line, X(<name>) in body/registry.cpp's list. That makes
// <name> a value of body.model (its summary joins the parameter's documentation), and the closed
// loop, the event finder and the trace's pose-jump test use it through registry().
// Registered: ode (the MiRo-e in the Open Dynamics Engine, default), kinematic (a unicycle).
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "body/body.hpp"
#include "common/registry.hpp"

namespace revreplay::body {

class Kind {
 public:
  virtual ~Kind() = default;
  // One line for the parameter's documentation.
  virtual std::string summary() const = 0;
  virtual std::unique_ptr<Body> make(const BodyConfig& cfg) const = 0;
  // What the body can do at most (SpeedBounds); the event finder's scan is exact only if no
  // point of the robot moves faster.
  virtual SpeedBounds bounds(const BodyConfig& cfg) const = 0;
  // Whether the body can put its chassis box against the wall (body.wall_contact = box).
  virtual bool box_contact() const { return false; }
};

// The registered entries in the order of the body.model choice (the first is the default):
// names(), at(model::Params::body_model), index_of(name), documentation(head, between).
const Registry<Kind>& registry();
// The parameter's documentation: every entry with its summary.
inline std::string documentation() { return registry().documentation("robot body (body/):", ", "); }
// The registered body `name` (tests, benchmarks).
std::unique_ptr<Body> make_body(const std::string& name, const BodyConfig& cfg);

}  // namespace revreplay::body
