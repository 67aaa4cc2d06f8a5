// The service type revreplay/PlaceRobot (docs/ros.md): place the robot at rest at a pose, as a
// simulator's "set model state" does. Written by hand from its definition (no catkin here); the
// MD5 sums are the ones genmsg computes for it, so a node generated from the same .srv text
// (experiments/ros/srv/PlaceRobot.srv) talks to this one:
//   geometry_msgs/Pose2D pose
//   ---
//   bool success
//   string message
#pragma once

#include <geometry_msgs/Pose2D.h>
#include <ros/serialization.h>
#include <ros/service_traits.h>

#include <cstdint>
#include <string>

namespace revreplay::roslink {

struct PlaceRobotRequest {
  geometry_msgs::Pose2D pose;
};
struct PlaceRobotResponse {
  std::uint8_t success = 0;
  std::string message;
};
struct PlaceRobot {
  using Request = PlaceRobotRequest;
  using Response = PlaceRobotResponse;
  Request request;
  Response response;
};

}  // namespace revreplay::roslink

namespace ros {
namespace message_traits {
#define REVREPLAY_MSG_TRAITS(T, md5, type, def)                              \
  template <>                                                                \
  struct IsMessage<T> : TrueType {};                                         \
  template <>                                                                \
  struct MD5Sum<T> {                                                         \
    static const char* value() { return md5; }                               \
    static const char* value(const T&) { return value(); }                   \
  };                                                                         \
  template <>                                                                \
  struct DataType<T> {                                                       \
    static const char* value() { return type; }                              \
    static const char* value(const T&) { return value(); }                   \
  };                                                                         \
  template <>                                                                \
  struct Definition<T> {                                                     \
    static const char* value() { return def; }                               \
    static const char* value(const T&) { return value(); }                   \
  };
REVREPLAY_MSG_TRAITS(revreplay::roslink::PlaceRobotRequest, "271cb12677c4cd9bccbc642cd9258d1f", "revreplay/PlaceRobotRequest",
                     "geometry_msgs/Pose2D pose\n\n================================================================================\n"
                     "MSG: geometry_msgs/Pose2D\nfloat64 x\nfloat64 y\nfloat64 theta\n")
REVREPLAY_MSG_TRAITS(revreplay::roslink::PlaceRobotResponse, "937c9679a518e3a18d831e57125ea522", "revreplay/PlaceRobotResponse",
                     "bool success\nstring message\n")
#undef REVREPLAY_MSG_TRAITS
}  // namespace message_traits

namespace serialization {
template <>
struct Serializer<revreplay::roslink::PlaceRobotRequest> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.pose);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};
template <>
struct Serializer<revreplay::roslink::PlaceRobotResponse> {
  template <typename Stream, typename T>
  inline static void allInOne(Stream& stream, T m) {
    stream.next(m.success);
    stream.next(m.message);
  }
  ROS_DECLARE_ALLINONE_SERIALIZER
};
}  // namespace serialization

namespace service_traits {
#define REVREPLAY_SRV_TRAITS(T)                                         \
  template <>                                                           \
  struct MD5Sum<T> {                                                    \
    static const char* value() { return "3bd059df70d5e80971945ad044457a3c"; } \
    static const char* value(const T&) { return value(); }              \
  };                                                                    \
  template <>                                                           \
  struct DataType<T> {                                                  \
    static const char* value() { return "revreplay/PlaceRobot"; }       \
    static const char* value(const T&) { return value(); }              \
  };
REVREPLAY_SRV_TRAITS(revreplay::roslink::PlaceRobot)
REVREPLAY_SRV_TRAITS(revreplay::roslink::PlaceRobotRequest)
REVREPLAY_SRV_TRAITS(revreplay::roslink::PlaceRobotResponse)
#undef REVREPLAY_SRV_TRAITS
}  // namespace service_traits
}  // namespace ros
