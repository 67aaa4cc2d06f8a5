#include "ros/link.hpp"

#include <ros/master.h>
#include <ros/ros.h>

#include <cctype>
#include <cstdlib>

#include "cli/common.hpp"
#include "common/errors.hpp"

namespace revreplay::roslink {

Names::Names(const std::string& r)
    : robot(r), pose("/" + r + "/sensors/body_pose"), sonar("/" + r + "/sensors/sonar"), odom("/" + r + "/sensors/odom"),
      reward("/" + r + "/reward_value"), cmd_vel("/" + r + "/control/cmd_vel"), step("/" + r + "/lockstep/step"),
      state("/" + r + "/lockstep/state"), place("/" + r + "/sim/place"), reset("/" + r + "/sim/reset") {}

std::string robot_name(const std::string& option) {
  std::string n = option;
  if (n.empty())
    if (const char* env = std::getenv("MIRO_ROBOT_NAME"); env && *env) n = env;
  if (n.empty()) n = "miro";
  bool ok = std::isalpha(static_cast<unsigned char>(n[0])) != 0;
  for (char c : n) ok = ok && (std::isalnum(static_cast<unsigned char>(c)) || c == '_');
  if (!ok)
    throw InputError("robot name '" + shown(n) + "' (--robot-name or MIRO_ROBOT_NAME) is not a ROS name (a letter, then "
                     "letters, digits or '_')");
  return n;
}

std::vector<char*> without_remaps(int argc, char** argv, std::map<std::string, std::string>& remaps) {
  std::vector<char*> out;
  for (int i = 0; i < argc; ++i) {
    const std::string a = argv[i];
    const auto k = a.find(":=");
    if (i > 0 && k != std::string::npos && a.rfind("--", 0) != 0) remaps[a.substr(0, k)] = a.substr(k + 2);
    else out.push_back(argv[i]);
  }
  return out;
}

bool parse_options(int argc, char** argv, const boost::program_options::options_description& desc,
                   boost::program_options::variables_map& vm, const char* usage, std::map<std::string, std::string>& remaps) {
  std::vector<char*> args = without_remaps(argc, argv, remaps);
  return cli::parse(int(args.size()), args.data(), desc, vm, usage);
}

void init(const std::map<std::string, std::string>& remaps, const std::string& node_name, bool anonymous) {
  std::uint32_t opts = ros::init_options::NoSigintHandler;
  if (anonymous) opts |= ros::init_options::AnonymousName;
  ros::init(remaps, node_name, opts);
}

void check_master(double timeout_s) {
  ros::master::setRetryTimeout(ros::WallDuration(timeout_s));
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(timeout_s);
  while (!ros::master::check()) {
    if (ros::WallTime::now() > until)
      throw InputError("no ROS master answers at " + ros::master::getURI() +
                       " (start roscore, or set ROS_MASTER_URI and ROS_IP; docs/ros.md)");
    ros::WallDuration(0.1).sleep();
  }
}

std::string topic_type(const std::string& topic) {
  ros::master::V_TopicInfo topics;
  if (!ros::master::getTopics(topics)) return "";
  for (const auto& t : topics)
    if (t.name == topic) return t.datatype;
  return "";
}

void check_types(const std::vector<std::pair<std::string, std::string>>& wanted, const std::string& who) {
  ros::master::V_TopicInfo topics;
  if (!ros::master::getTopics(topics)) return;
  for (const auto& [name, type] : wanted)
    for (const auto& t : topics)
      if (t.name == name && t.datatype != type)
        throw InputError("topic " + name + " carries " + t.datatype + ", but " + who + " uses " + type +
                         " there (another node publishes the wrong type; docs/ros.md lists the topics)");
}

namespace {
constexpr double kPi = 3.141592653589793238462643383279502884;  // std::numbers::pi (C++17 here: ROS 1's headers)
}
double to_miro_heading(double theta) { return theta > kPi ? theta - 2 * kPi : theta; }
double from_miro_heading(double theta) { return theta < 0 ? theta + 2 * kPi : theta; }

}  // namespace revreplay::roslink
