// trace --bag (cli/cmd_trace.cpp): a recorded robot run as a trajectory. The rows are written as
// the CSV text `trace --trajectory` reads and parsed by the same reader, so a bag and the same
// trajectory as CSV drive the network identically (docs/ros.md, "rosbag").
#include <geometry_msgs/Pose2D.h>
#include <nav_msgs/Odometry.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <std_msgs/UInt8.h>

#include <cmath>
#include <set>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "io/csv.hpp"
#include "ros/link.hpp"
#include "sim/task.hpp"

namespace revreplay::cli {

BagTrajectory read_bag_trajectory(const std::string& path, const std::string& pose_topic, const std::string& reward_topic,
                                  const model::Params& p) {
  ros::Time::init();
  rosbag::Bag bag;
  try {
    bag.open(path, rosbag::bagmode::Read);
  } catch (const rosbag::BagException& e) {
    throw InputError("--bag '" + shown(path) + "' cannot be read as a rosbag: " + e.what());
  }
  BagTrajectory out;
  std::string listing;
  {
    rosbag::View all(bag);
    std::set<std::string> seen;
    for (const rosbag::ConnectionInfo* c : all.getConnections()) {
      if (!seen.insert(c->topic).second) continue;
      listing += (listing.empty() ? "" : ", ") + c->topic + " (" + c->datatype + ")";
      if (c->topic == pose_topic) out.pose_type = c->datatype;
      if (c->topic == reward_topic && c->datatype != roslink::kRewardType)
        throw InputError("--reward-topic " + reward_topic + " in " + path + " carries " + c->datatype + ", not " + roslink::kRewardType);
    }
  }
  if (out.pose_type.empty())
    throw InputError("--pose-topic " + pose_topic + " is not in " + path + " (it has " + (listing.empty() ? "no topics" : listing) + ")");
  if (out.pose_type != roslink::kPoseType && out.pose_type != roslink::kOdomType)
    throw InputError("--pose-topic " + pose_topic + " in " + path + " carries " + out.pose_type + ", not " + roslink::kPoseType +
                     " or " + roslink::kOdomType);
  if (!reward_topic.empty() && listing.find(reward_topic + " (") == std::string::npos)
    throw InputError("--reward-topic " + reward_topic + " is not in " + path + " (it has " + listing + ")");

  // The reward at a pose message: the last reward message recorded at or before it (bag times).
  std::vector<std::pair<std::uint64_t, int>> rewards;
  if (!reward_topic.empty())
    for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(reward_topic)))
      if (const auto r = m.instantiate<std_msgs::UInt8>()) rewards.emplace_back(m.getTime().toNSec(), r->data != 0 ? 1 : 0);
  const sim::Task task(p);
  std::string text = "t,x,y,theta,reward\n";
  bool first = true;
  std::int64_t ns0 = 0;
  double last_t = -1;
  std::size_t next_reward = 0;
  int reward = 0;
  for (const rosbag::MessageInstance& m : rosbag::View(bag, rosbag::TopicQuery(pose_topic))) {
    const ros::Time recorded = m.getTime();
    ros::Time stamp = recorded;
    double x = 0, y = 0, theta = 0;
    if (const auto q = m.instantiate<geometry_msgs::Pose2D>()) {
      x = q->x, y = q->y, theta = roslink::from_miro_heading(q->theta);
    } else if (const auto o = m.instantiate<nav_msgs::Odometry>()) {
      const auto& qq = o->pose.pose.orientation;
      x = o->pose.pose.position.x, y = o->pose.pose.position.y;
      theta = std::atan2(2 * (qq.w * qq.z + qq.x * qq.y), 1 - 2 * (qq.y * qq.y + qq.z * qq.z));
      stamp = o->header.stamp;
    } else {
      continue;
    }
    while (next_reward < rewards.size() && rewards[next_reward].first <= recorded.toNSec()) reward = rewards[next_reward++].second;
    ++out.messages;
    const std::int64_t ns = std::int64_t(stamp.toNSec());
    if (first) ns0 = ns, first = false;
    const double t = double(ns - ns0) * 1e-9;
    if (t <= last_t) {  // a message at the previous row's time (or before): dropped
      ++out.dropped;
      continue;
    }
    last_t = t;
    const int rw = reward_topic.empty() ? (task.in_goal(1, x, y) ? 1 : 0) : reward;
    for (double v : {t, x, y, theta}) {
      io::append_number(text, v);
      text += ',';
    }
    text += std::to_string(rw) + "\n";
  }
  out.csv = text;
  out.rows = io::parse_trajectory(text, path + " (" + pose_topic + ")");
  return out;
}

}  // namespace revreplay::cli
