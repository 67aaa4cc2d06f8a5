// What ros-robot, ros-run and trace --bag share: the robot's topic names and types (the published
// implementation's interface, docs/ros.md), the node's start, and the checks that turn a missing
// master or a wrong message type into an error naming the topic.
#pragma once

#include <boost/program_options.hpp>
#include <map>
#include <string>
#include <utility>
#include <vector>

namespace revreplay::roslink {

namespace po = boost::program_options;

// The topics, services and their types under /<robot> (docs/ros.md's table).
struct Names {
  std::string robot;                       // without the leading '/'
  std::string pose, sonar, odom, reward;   // published by the robot
  std::string cmd_vel;                     // subscribed by the robot
  std::string step, state;                 // the lockstep protocol (revreplay's own)
  std::string place, reset;                // services
  explicit Names(const std::string& robot_name);
};
inline constexpr const char* kPoseType = "geometry_msgs/Pose2D";
inline constexpr const char* kSonarType = "sensor_msgs/Range";
inline constexpr const char* kOdomType = "nav_msgs/Odometry";
inline constexpr const char* kRewardType = "std_msgs/UInt8";
inline constexpr const char* kCmdType = "geometry_msgs/TwistStamped";
inline constexpr const char* kLockstepType = "std_msgs/Float64MultiArray";
inline constexpr const char* kClockType = "rosgraph_msgs/Clock";

// --robot-name, else $MIRO_ROBOT_NAME, else "miro" (InputError if it is not a ROS name).
std::string robot_name(const std::string& option);
// The command's arguments without ROS's remapping arguments (name:=value, as roslaunch adds
// __name:= and __log:=), which go to `remaps`.
std::vector<char*> without_remaps(int argc, char** argv, std::map<std::string, std::string>& remaps);
// A ROS command's options: its remapping arguments into `remaps`, the rest parsed by cli::parse
// (false: --help was printed).
bool parse_options(int argc, char** argv, const po::options_description& desc, po::variables_map& vm, const char* usage, std::map<std::string, std::string>& remaps);
// ros::init for a command, without roscpp's SIGINT handler: revreplay's own
// (common/interrupt.hpp) stops the command.
void init(const std::map<std::string, std::string>& remaps, const std::string& node_name, bool anonymous);
// The master at ROS_MASTER_URI answers within `timeout_s`, else InputError saying where it looked.
void check_master(double timeout_s);
// Every (topic, type) pair that the master knows with another type: InputError naming the topic,
// the type found and the type wanted.
void check_types(const std::vector<std::pair<std::string, std::string>>& wanted, const std::string& who);
// The type the master lists for `topic` ("" if none).
std::string topic_type(const std::string& topic);

// The published node's heading: Pose2D theta in (-pi, pi] as the MiRo reports it; the network's
// heading in [0, 2pi). Both ways are exact for every double in range (Sterbenz: the subtraction
// of 2 pi from theta in [pi, 2 pi) is exact, and so is adding it back).
double to_miro_heading(double theta);
double from_miro_heading(double theta);

}  // namespace revreplay::roslink
