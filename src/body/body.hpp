// The robot, as the rest of revreplay sees it: a pose, a (v, omega) command, a nose sonar and
// wall contact. The implementations are registered in body/registry.hpp (body.model): a
// kinematic unicycle (fast sweeps, tests) and an Open Dynamics Engine rigid-body MiRo-e
// (default). The body knows nothing of neurons.
#pragma once

#include <atomic>
#include <memory>
#include <string>
#include <vector>

namespace revreplay::body {

struct Pose {
  double x = 0;      // m, axle centre
  double y = 0;      // m
  double theta = 0;  // rad in [0, 2pi), anticlockwise from +x
};

struct Twist {
  double vx = 0;     // m/s, world frame, axle centre
  double vy = 0;     // m/s
  double omega = 0;  // rad/s
};

struct BodyConfig {
  double arena_radius = 1.0;     // m, circular wall centred on the origin
  double mass = 3.3;             // kg, chassis
  double wheel_track = 0.164;    // m
  double wheel_diameter = 0.09;  // m
  double max_wheel_speed = 0.4;  // m/s, rim speed limit of each wheel
  double sonar_offset = 0.15;    // m, nose sonar ahead of the axle along the heading
  double sonar_max = 1.0;        // m, readings beyond are reported as sonar_max
  double physics_dt = 0.01;      // s, fixed rigid-body step (ODE body)
  bool box_contact = false;      // ODE body: the chassis box, not the footprint disc, meets the wall
  // Polled between physics substeps (a long step() is interruptible: it throws revreplay::Stopped,
  // common/stop.hpp); not owned, may be null.
  const std::atomic<bool>* stop = nullptr;
};

// The most a body can move: the bounds the event finder's scan relies on (a goal entry or a
// sonar crossing is never stepped over while no point of the robot moves faster than these) and
// the pose-jump test of a trajectory (a move beyond what the body can make is a new start).
struct SpeedBounds {
  double linear = 0;   // m/s, speed of the axle centre
  double angular = 0;  // rad/s, turn rate
};

// A differential drive whose wheels saturate at max_wheel_speed: |v| <= max_wheel_speed and
// |omega| <= 2 max_wheel_speed / wheel_track.
inline SpeedBounds differential_drive_bounds(const BodyConfig& c) {
  return {c.max_wheel_speed, 2.0 * c.max_wheel_speed / c.wheel_track};
}

class Body {
 public:
  virtual ~Body() = default;
  // Place the robot at rest at p (teleport; clears contact state).
  virtual void reset(const Pose& p) = 0;
  // Desired forward speed (m/s) and turn rate (rad/s), held until the next command. Mapped to
  // wheel speeds by differential-drive kinematics; each wheel saturates at max_wheel_speed.
  virtual void command(double v, double omega) = 0;
  // Advance by dt > 0 seconds (any dt; the ODE body substeps at physics_dt, the last substep
  // shortened so that exactly dt elapses).
  virtual void step(double dt) = 0;
  virtual double time() const = 0;       // s since construction
  virtual Pose pose() const = 0;
  virtual Twist twist() const = 0;
  // Nose sonar range (m) along the heading to the arena wall, in [0, sonar_max]; a nose outside
  // the arena reads 0.
  virtual double sonar() const = 0;
  // Whether the body touched the arena wall during the last step().
  virtual bool wall_contact() const = 0;
  // Complete dynamic state, to roll back a step when an event is located inside it.
  virtual std::vector<double> save() const = 0;
  virtual void restore(const std::vector<double>& state) = 0;
  virtual std::string name() const = 0;
};


}  // namespace revreplay::body
