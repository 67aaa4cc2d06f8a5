// revreplay ros-robot: revreplay's arena and robot (body.model, every arena and task parameter)
// served as a ROS robot under /<robot>, with the published implementation's topics (docs/ros.md):
// it publishes the pose, the sonar, odometry, the reward and (simulated time) /clock, obeys
// control/cmd_vel, and offers the place and reset services. Three clocks: real time, simulated
// time at a rate, and lockstep (one control period per command; ros-run's exact protocol).
#include <geometry_msgs/Pose2D.h>
#include <geometry_msgs/TwistStamped.h>
#include <nav_msgs/Odometry.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/Range.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_msgs/UInt8.h>
#include <std_srvs/Empty.h>

#include <algorithm>
#include <cmath>
#include <deque>
#include <iostream>
#include <unordered_map>

#include "body/registry.hpp"
#include "cli/common.hpp"
#include "cli/run.hpp"
#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "ros/link.hpp"
#include "ros/lockstep.hpp"
#include "ros/place_robot.hpp"
#include "sim/closed_loop.hpp"
#include "sim/preflight.hpp"
#include "sim/task.hpp"

namespace revreplay::roslink {
namespace {

constexpr const char* kUsage =
    "usage: revreplay ros-robot [--robot-name miro] [--clock realtime|rate|lockstep] [--rate 10] [--period 0.01]\n"
    "                           [--duration S] [--body ode|kinematic] [--preset ...] [--set key=value ...]\n"
    "\n"
    "Serves revreplay's arena and robot as a ROS robot under /<robot-name> (default $MIRO_ROBOT_NAME, else\n"
    "miro): publishes sensors/body_pose (Pose2D), sensors/sonar (Range), sensors/odom (Odometry),\n"
    "reward_value (UInt8) and, in simulated time, /clock; obeys control/cmd_vel (TwistStamped, each wheel\n"
    "clipped to body.max_wheel_speed); services sim/place (revreplay/PlaceRobot) and sim/reset\n"
    "(std_srvs/Empty). --clock lockstep advances one --period per command (docs/ros.md). Needs a\n"
    "running roscore (ROS_MASTER_URI). Stops on Ctrl-C or after --duration simulated seconds.";

enum class ClockMode { realtime, rate, lockstep };

po::options_description robot_options() {
  po::options_description desc("ros-robot options");
  desc.add_options()
      ("robot-name", po::value<std::string>(), "the robot's name: topics under /<name> (default $MIRO_ROBOT_NAME, else miro)")
      ("clock", po::value<std::string>()->default_value("realtime"), "realtime | rate | lockstep (docs/ros.md)")
      ("rate", po::value<double>()->default_value(10.0), "--clock rate: simulated seconds per wall-clock second")
      ("period", po::value<double>()->default_value(0.01), "control period (s of simulated time per step)")
      ("duration", po::value<double>()->default_value(0.0), "stop after this many simulated seconds (0: on Ctrl-C)")
      ("body", po::value<std::string>(), "robot body: ode|kinematic (body.model)");
  cli::add_model_options(desc);
  return desc;
}

class Server {
 public:
  Server(const model::Params& p, const Names& n, ClockMode mode, double period)
      : p_(p), n_(n), mode_(mode), period_(period), task_(p), body_(body::registry().at(p.body_model).make(sim::body_config(p))) {
    nh_.setCallbackQueue(&queue_);
    home_ = {p.start1_x, p.start1_y, p.start1_theta};  // trial 1's start (sim::Task::start_pose)
    body_->reset(home_);
    pose_ = nh_.advertise<geometry_msgs::Pose2D>(n.pose, 10, true);
    sonar_ = nh_.advertise<sensor_msgs::Range>(n.sonar, 10, true);
    odom_ = nh_.advertise<nav_msgs::Odometry>(n.odom, 10, true);
    reward_ = nh_.advertise<std_msgs::UInt8>(n.reward, 10, true);
    const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
    cmd_ = nh_.subscribe(n.cmd_vel, 100, &Server::on_cmd, this, fast);
    if (mode_ != ClockMode::realtime) clock_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10, true);
    if (mode_ == ClockMode::lockstep) {
      state_ = nh_.advertise<std_msgs::Float64MultiArray>(n.state, 1000);
      step_ = nh_.subscribe(n.step, 1000, &Server::on_step, this, fast);
    }
    place_ = nh_.advertiseService(n.place, &Server::on_place, this);
    reset_ = nh_.advertiseService(n.reset, &Server::on_reset, this);
    publish();
  }

  // Serves until Ctrl-C or until `duration` simulated seconds have passed (0: no limit).
  void run(double duration, double rate) {
    const auto& stop = interrupt::flag();
    auto done = [&] { return stop.load() || !ros::ok() || (duration > 0 && clock_t_ >= duration - 1e-9); };
    if (mode_ == ClockMode::lockstep) {
      while (!done()) queue_.callAvailable(ros::WallDuration(0.05));
      return;
    }
    const ros::WallDuration tick(mode_ == ClockMode::rate ? period_ / rate : period_);
    ros::WallTime next = ros::WallTime::now();
    while (!done()) {
      next += tick;
      queue_.callAvailable();
      body_->command(v_, w_);
      advance(period_);
      for (ros::WallTime now = ros::WallTime::now(); now < next && !stop.load(); now = ros::WallTime::now())
        queue_.callAvailable(std::min(next - now, ros::WallDuration(0.01)));
      if (ros::WallTime::now() - next > ros::WallDuration(10 * tick.toSec())) next = ros::WallTime::now();  // fell behind
    }
  }

 private:
  void advance(double dt) {
    body_->step(dt);
    publish();
  }

  ros::Time stamp() const { return mode_ == ClockMode::realtime ? ros::Time::now() : ros::Time(clock_t_); }

  // Every sensor topic, then /clock (simulated time: the body's time, never going backwards).
  void publish() {
    const body::Pose q = body_->pose();
    const body::Twist tw = body_->twist();
    clock_t_ = std::max(clock_t_, body_->time());
    geometry_msgs::Pose2D pose;
    pose.x = q.x;
    pose.y = q.y;
    pose.theta = to_miro_heading(q.theta);
    pose_.publish(pose);
    sensor_msgs::Range r;
    r.header.stamp = stamp();
    r.header.frame_id = n_.robot + "/sonar";
    r.radiation_type = sensor_msgs::Range::ULTRASOUND;
    r.field_of_view = 0.26f;
    r.min_range = 0.0f;
    r.max_range = float(p_.sonar_max);
    r.range = float(body_->sonar());
    sonar_.publish(r);
    nav_msgs::Odometry o;
    o.header = r.header;
    o.header.frame_id = n_.robot + "/odom";
    o.child_frame_id = n_.robot + "/base_link";
    o.pose.pose.position.x = q.x;
    o.pose.pose.position.y = q.y;
    o.pose.pose.orientation.z = std::sin(0.5 * q.theta);
    o.pose.pose.orientation.w = std::cos(0.5 * q.theta);
    o.twist.twist.linear.x = tw.vx * std::cos(q.theta) + tw.vy * std::sin(q.theta);  // body frame
    o.twist.twist.linear.y = -tw.vx * std::sin(q.theta) + tw.vy * std::cos(q.theta);
    o.twist.twist.angular.z = tw.omega;
    odom_.publish(o);
    std_msgs::UInt8 rw;
    rw.data = task_.in_goal(1, q.x, q.y) ? 1 : 0;
    reward_.publish(rw);
    if (mode_ != ClockMode::realtime) {
      rosgraph_msgs::Clock c;
      c.clock = ros::Time(clock_t_);
      clock_.publish(c);
    }
  }

  void on_cmd(const geometry_msgs::TwistStamped::ConstPtr& m) {
    v_ = m->twist.linear.x;
    w_ = m->twist.angular.z;
    if (!std::isfinite(v_) || !std::isfinite(w_)) v_ = w_ = 0;  // a NaN command stops the robot
    if (mode_ != ClockMode::lockstep) return;
    body_->command(v_, w_);
    advance(period_);  // lockstep: one control period per command
  }

  void on_step(const std_msgs::Float64MultiArray::ConstPtr& m) {
    const std::vector<double>& d = m->data;
    if (d.size() < lockstep::kQuerySize) return;
    switch (int(d[1])) {
      case lockstep::kStep:
        if (d.size() != lockstep::kStepSize) return;
        body_->command(d[2], d[3]);
        if (d[5] != 0) keep(long(d[0]), body_->save());
        advance(d[4]);
        break;
      case lockstep::kRestore: {
        if (d.size() != lockstep::kRestoreSize) return;
        const auto it = snaps_.find(long(d[2]));
        if (it == snaps_.end()) throw std::runtime_error("lockstep: restore of a state never kept (seq " + std::to_string(long(d[2])) + ")");
        body_->restore(it->second);
        publish();
        break;
      }
      default:
        break;  // kQuery
    }
    reply(d[0]);
  }

  void keep(long seq, std::vector<double> s) {
    snaps_[seq] = std::move(s);
    order_.push_back(seq);
    while (order_.size() > 100000) {
      snaps_.erase(order_.front());
      order_.pop_front();
    }
  }

  void reply(double seq) {
    const body::Pose q = body_->pose();
    const body::Twist tw = body_->twist();
    std_msgs::Float64MultiArray r;
    r.layout.dim.resize(1);
    r.layout.dim[0].label = lockstep::kReplyLabel;
    r.layout.dim[0].size = r.layout.dim[0].stride = lockstep::kReplySize;
    r.data = {seq, body_->time(), q.x, q.y, q.theta, tw.vx, tw.vy, tw.omega, body_->sonar(), body_->wall_contact() ? 1.0 : 0.0};
    state_.publish(r);
  }

  bool on_place(PlaceRobotRequest& req, PlaceRobotResponse& res) {
    const body::Pose q{req.pose.x, req.pose.y, from_miro_heading(req.pose.theta)};
    if (!std::isfinite(q.x) || !std::isfinite(q.y) || !std::isfinite(q.theta) || std::hypot(q.x, q.y) >= p_.arena_radius) {
      res.success = 0;
      res.message = "pose outside the arena (radius " + std::to_string(p_.arena_radius) + " m)";
      return true;
    }
    body_->reset(q);
    v_ = w_ = 0;
    publish();
    res.success = 1;
    res.message = "placed";
    return true;
  }

  bool on_reset(std_srvs::Empty::Request&, std_srvs::Empty::Response&) {
    body_->reset(home_);
    v_ = w_ = 0;
    publish();
    return true;
  }

  const model::Params& p_;
  const Names& n_;
  const ClockMode mode_;
  const double period_;
  const sim::Task task_;
  std::unique_ptr<body::Body> body_;
  body::Pose home_;
  ros::NodeHandle nh_;
  ros::CallbackQueue queue_;
  ros::Publisher pose_, sonar_, odom_, reward_, clock_, state_;
  ros::Subscriber cmd_, step_;
  ros::ServiceServer place_, reset_;
  double v_ = 0, w_ = 0, clock_t_ = 0;
  std::unordered_map<long, std::vector<double>> snaps_;
  std::deque<long> order_;
};

}  // namespace

int cmd_ros_robot(int argc, char** argv) {
  po::variables_map vm;
  std::map<std::string, std::string> remaps;  // (roslaunch's __name:= and __log:=)
  if (!parse_options(argc, argv, robot_options(), vm, kUsage, remaps)) return 0;
  const io::ResolvedConfig rc = cli::resolve_run_model(vm);
  const std::string clock = vm["clock"].as<std::string>();
  const ClockMode mode = clock == "realtime" ? ClockMode::realtime
                         : clock == "rate"   ? ClockMode::rate
                         : clock == "lockstep" ? ClockMode::lockstep
                                               : throw InputError("--clock '" + shown(clock) + "' is not one of realtime|rate|lockstep");
  const double rate = vm["rate"].as<double>(), period = vm["period"].as<double>(), duration = vm["duration"].as<double>();
  if (!(rate > 0 && rate <= 1e6)) throw InputError("--rate must be in (0, 1e6]");
  if (!(period >= 1e-4 && period <= 1)) throw InputError("--period must be in [0.0001, 1] s");
  if (!(duration >= 0 && std::isfinite(duration))) throw InputError("--duration must be >= 0 s");
  const Names names(robot_name(vm.count("robot-name") ? vm["robot-name"].as<std::string>() : ""));
  sim::preflight(rc.params);
  init(remaps, names.robot + "_robot", false);
  check_master(5.0);
  // Before the node starts: nodes started after it follow its clock (roscpp then subscribes /clock
  // in this node too, which changes nothing here: it paces itself on the wall clock).
  ros::param::set("/use_sim_time", mode != ClockMode::realtime);
  check_types({{names.pose, kPoseType}, {names.sonar, kSonarType}, {names.odom, kOdomType}, {names.reward, kRewardType},
               {names.cmd_vel, kCmdType}, {names.step, kLockstepType}, {names.state, kLockstepType}, {"/clock", kClockType}},
              "ros-robot");
  Server server(rc.params, names, mode, period);
  std::cerr << "ros-robot: serving /" << names.robot << " (" << body::registry().names()[std::size_t(rc.params.body_model)] << " body, clock " << clock << ") at "
            << ros::master::getURI() << "\n";
  server.run(duration, rate);
  interrupt::commit();
  ros::shutdown();
  return 0;
}

}  // namespace revreplay::roslink
