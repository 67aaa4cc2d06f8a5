// ros-run's robot: a body::Body whose every call goes to a ROS robot, behind the closed loop's
// RobotLink seam (sim/closed_loop.hpp), so that the loop, its clocks, decisions and random streams
// are those of `revreplay run`. Two modes:
//   lockstep  each call that moves or reads the robot is one request and one reply of the lockstep
//             protocol (ros/lockstep.hpp) with ros-robot --clock lockstep: the trials equal run's
//             byte for byte, on every engine (the exact clock's look-ahead and rollback included).
//   realtime  the published node's way: cmd_vel out every control period, the latest body_pose,
//             sonar (and reward_value) in; the period is kept on ROS time (simulated time when the
//             robot publishes /clock and /use_sim_time is set) and its jitter measured. Only the
//             counted clock (the published 10 ms loop) runs in real time: the exact clock runs the
//             body ahead of the network and rolls it back, which a real robot cannot do.
// The start of a trial is a placement (sim/place, simulators) or a drive to the start pose as the
// published node does (a real robot). A robot silent for --robot-timeout stops the run.
#pragma once

#include <atomic>
#include <memory>
#include <optional>
#include <string>

#include "ros/link.hpp"
#include "sim/closed_loop.hpp"

namespace revreplay::roslink {

enum class Mode { lockstep, realtime };
enum class Start { place, drive };

struct LinkOptions {
  std::string robot;          // the robot's name (Names)
  Mode mode = Mode::lockstep;
  Start start = Start::place;
  bool reward_topic = false;  // the goal test from reward_value (realtime), not from the pose
  double timeout = 5;         // s of wall-clock time without a reply or a pose: the robot is lost
  double period = 0.01;       // s, the control period of a drive to the start
};

class Link final : public sim::RobotLink {
 public:
  // `stop` is the run's stop flag: set (and Stopped thrown) on Ctrl-C or a lost robot.
  Link(const LinkOptions& o, std::atomic<bool>& stop);
  ~Link() override;
  // Waits for the robot (InputError naming the topic if it does not answer within the time-out).
  void connect();
  std::unique_ptr<body::Body> make_body(const body::BodyConfig& cfg) override;
  std::optional<bool> at_goal() override;
  // Why the run stopped, if the robot failed ("" otherwise).
  const std::string& failure() const;
  // The manifest's "ros" object: mode, topics, control period, jitter, round trips.
  std::string manifest_json() const;
  const Names& names() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

}  // namespace revreplay::roslink
