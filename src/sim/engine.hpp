// One interface for the network engines: what a driver (the closed loop, sim/closed_loop.cpp; a
// trace, sim/trace.cpp) asks of the network, whichever way it is advanced.
//
//   engine                  file                          advanced by (its clock)
//   PublishedEngine         sim/published_engine.*        the published 10 ms iteration (model/
//                                                         published_stepper.hpp), one explore() or
//                                                         reward_iteration() per iteration: the
//                                                         counted clock
//   ActiveSetEngine         sim/active_set_engine.cpp     CVODE on what moves, the rest in closed
//                                                         form, to the exact switch times
//   FullStateEngine         sim/full_state_engine.cpp     a fixed-step integrator (Euler) on the
//                                                         whole state, to the exact switch times
// The two continuous engines share ContinuousEngine (sim/continuous_engine.hpp: the drive, the
// path, the transitions, the observation); make_continuous_engine picks the one the integrator's
// registry entry names (integrate/registry.hpp, Scope). Every engine runs the task protocol
// (sim/protocol.hpp), which it owns here: the phase, the replay path and plan, the event log.
//
// The transitions act at the engine's time: the continuous engines' own clock t(), the published
// engine's set_time() (the driver's clock: the robot clock of the closed loop, a trajectory row's t).
#pragma once

#include <string>
#include <vector>

#include "integrate/integrator.hpp"
#include "model/network.hpp"
#include "model/params.hpp"
#include "model/replay/mechanism.hpp"
#include "sim/protocol.hpp"

namespace revreplay::sim {

// The network's observables at one time (a trace's sample).
struct Observation {
  double t = 0;
  const double* I = nullptr;            // (N) A
  const double* x = nullptr;            // (N) Hz
  const double* psi = nullptr;          // (N)
  const double* D = nullptr;            // (N)
  const double* F = nullptr;            // (N)
  const double* place_input = nullptr;  // (N) A, last exploration value during the reward
  const double* ytilde = nullptr;       // (A)
  const double* y = nullptr;            // (A) the y of the eligibility (y - y~ = target at the goal)
};

class Engine {
 public:
  explicit Engine(const model::Params& p) : proto_(p) {}
  virtual ~Engine() = default;
  Engine(const Engine&) = delete;
  Engine& operator=(const Engine&) = delete;

  // ---- the protocol
  Phase phase() const { return proto_.phase(); }
  const Protocol& protocol() const { return proto_; }
  std::vector<EngineEvent>& events() { return proto_.events(); }
  // The replay mechanism's random stream (replay.mechanism = shuffled); not owned.
  void set_replay_draws(model::replay::Draws* draws) { proto_.set_replay_draws(draws); }
  // The disruption's stream (replay.disruption) and the trial it applies to (Protocol).
  void set_disruption_draws(model::replay::Draws* draws) { proto_.set_disruption_draws(draws); }
  void set_trial(int trial) { proto_.set_trial(trial); }
  // The cells visited since the last psi/eligibility reset, and the plan of the last reward onset.
  const model::replay::Path& replay_path() const { return proto_.path(); }
  const model::replay::Plan& replay_plan() const { return proto_.plan(); }

  // ---- transitions, at the engine's time (the protocol's, plus their numerical part)
  virtual void begin_reward() = 0;  // the goal: the tag, the plan
  virtual void begin_wall() = 0;    // wall.network = running, or the published wall procedure and hold
  virtual void end_hold() = 0;      // the manoeuvre's end
  virtual void reset(const char* why) = 0;  // psi and e reset (a timeout, a robot stuck at the wall)
  virtual void trial_reset() = 0;           // between trials (trial.reset)
  // learn.exploration_y = sample: the decision's action values, held as y until the next one.
  virtual void set_held_y(const double* y) = 0;
  // The transitions a reward signal asks for (Protocol::on_signal: a trajectory's reward column,
  // +1 at the goal, -1 at a wall, 0 exploring), in the protocol's order.
  void apply_signal(int reward) {
    const SignalActions a = proto_.on_signal(reward);
    if (a.end_hold) end_hold();
    if (a.begin_wall) begin_wall();
    if (a.begin_reward) begin_reward();
  }

  // ---- the decision inputs and the observables, now
  virtual const double* ytilde() = 0;  // noise-free action means y~ (A)
  virtual const double* rates() = 0;   // place-cell rates x (N)
  virtual const Observation& observe() = 0;
  virtual const double* weights() = 0;      // column-major A x N
  virtual const double* eligibility() = 0;  // column-major A x N
  virtual integrate::Stats stats() const = 0;
  virtual std::string integrator_name() const = 0;

 protected:
  Protocol proto_;
};

// The place input plan segment `s` injects: the onset pose's (`onset`), or the field centre's of
// its cell (computed into `buf`, 100 values).
inline const double* segment_place_input(const model::Network& net, const model::replay::Segment& s, const double* onset,
                                         double* buf) {
  if (s.cell == model::replay::kOnsetPose) return onset;
  net.place_input(net.centre_x(s.cell), net.centre_y(s.cell), buf);
  return buf;
}

}  // namespace revreplay::sim
