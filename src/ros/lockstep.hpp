// The lockstep protocol between ros-run and ros-robot (docs/ros.md, "lockstep"): every body call
// of the closed loop that moves or reads the robot is one request on /<robot>/lockstep/step and one
// reply on /<robot>/lockstep/state, both std_msgs/Float64MultiArray, so every number crosses the
// wire as the double it is. The robot advances only when a request arrives: the same calls in the
// same order on the same body as in `revreplay run`, hence the same trials to the bit.
#pragma once

#include <cstddef>

namespace revreplay::roslink::lockstep {

// Request: data[0] = seq (1, 2, ...), data[1] = op, then the op's arguments.
enum Op : int {
  kStep = 1,     // [seq, op, v, omega, dt, snapshot]: command(v, omega); if snapshot, keep save() under seq; step(dt)
  kRestore = 2,  // [seq, op, token]: restore the state kept under seq `token`
  kQuery = 3,    // [seq, op]: the state now (after a placement)
};
inline constexpr std::size_t kStepSize = 6, kRestoreSize = 3, kQuerySize = 2;

// Reply: the request's seq, then the body after it (Body's accessors).
enum Field : std::size_t { kSeq, kTime, kX, kY, kTheta, kVx, kVy, kOmega, kSonar, kContact, kReplySize };
// The labels of the reply's layout (MultiArrayDimension.label).
inline constexpr const char* kReplyLabel = "seq,t,x,y,theta,vx,vy,omega,sonar,contact";
inline constexpr const char* kRequestLabel = "seq,op,args";

// What Body::save() returns on ros-run's side: a token naming the step whose snapshot the robot keeps.
inline constexpr double kTokenTag = 23.0;

}  // namespace revreplay::roslink::lockstep
