#include "ros/remote_body.hpp"

#include <geometry_msgs/Pose2D.h>
#include <geometry_msgs/TwistStamped.h>
#include <ros/callback_queue.h>
#include <ros/ros.h>
#include <sensor_msgs/Range.h>
#include <std_msgs/Float64MultiArray.h>
#include <std_msgs/UInt8.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "body/arena.hpp"
#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "common/stop.hpp"
#include "io/manifest.hpp"
#include "ros/lockstep.hpp"
#include "ros/place_robot.hpp"

namespace revreplay::roslink {

namespace ls = lockstep;

struct Link::Impl {
  Impl(const LinkOptions& o, std::atomic<bool>& s) : opt(o), names(o.robot), stop(s) { nh.setCallbackQueue(&queue); }

  const LinkOptions opt;
  const Names names;
  std::atomic<bool>& stop;
  std::string failure;
  ros::NodeHandle nh;
  ros::CallbackQueue queue;
  ros::Publisher step_pub, cmd_pub;
  ros::Subscriber state_sub, pose_sub, sonar_sub, reward_sub;

  // The robot as last seen.
  double t = 0, sonar = 1, v = 0, w = 0;
  body::Pose pose;
  body::Twist twist;
  bool contact = false;
  int reward = 0;
  // lockstep
  long seq = 0, got = -1;
  bool snapshot_next = false;
  // realtime
  long poses = 0;
  ros::WallTime last_pose;
  bool ticking = false;
  ros::Time next_tick;
  std::vector<double> late;  // s: wake-up time - the period's scheduled end, per control period
  long overruns = 0;
  // cost
  long round_trips = 0;
  double round_trip_wall = 0;

  // Ctrl-C, or the robot is lost: the run stops (the closed loop turns Stopped into an interrupt).
  void poll() {
    if (interrupt::flag().load()) stop.store(true);
    if (stop.load()) throw Stopped();
  }
  [[noreturn]] void fail(const std::string& why) {
    if (failure.empty()) failure = why;
    stop.store(true);
    throw Stopped();
  }

  void on_state(const std_msgs::Float64MultiArray::ConstPtr& m) {
    const auto& d = m->data;
    if (d.size() != ls::kReplySize || long(d[ls::kSeq]) != seq) return;  // a stale reply
    t = d[ls::kTime];
    pose = {d[ls::kX], d[ls::kY], d[ls::kTheta]};
    twist = {d[ls::kVx], d[ls::kVy], d[ls::kOmega]};
    sonar = d[ls::kSonar];
    contact = d[ls::kContact] != 0;
    got = seq;
  }
  void on_pose(const geometry_msgs::Pose2D::ConstPtr& m) {
    pose = {m->x, m->y, from_miro_heading(m->theta)};
    last_pose = ros::WallTime::now();
    ++poses;
  }
  void on_sonar(const sensor_msgs::Range::ConstPtr& m) { sonar = double(m->range); }
  void on_reward(const std_msgs::UInt8::ConstPtr& m) { reward = m->data; }

  // ---- lockstep: one request, one reply
  void request(std::vector<double> d) {
    const ros::WallTime t0 = ros::WallTime::now();
    d[0] = double(++seq);
    std_msgs::Float64MultiArray m;
    m.layout.dim.resize(1);
    m.layout.dim[0].label = ls::kRequestLabel;
    m.layout.dim[0].size = m.layout.dim[0].stride = std::uint32_t(d.size());
    m.data = std::move(d);
    step_pub.publish(m);
    const ros::WallTime until = t0 + ros::WallDuration(opt.timeout);
    while (got != seq) {
      queue.callAvailable(ros::WallDuration(0.02));
      poll();
      if (got != seq && ros::WallTime::now() > until)
        fail("no reply on " + names.state + " for " + num(opt.timeout) + " s: the robot is lost (is ros-robot --clock lockstep running under /" +
             names.robot + "?)" + type_note(names.state, kLockstepType));
    }
    ++round_trips;
    round_trip_wall += (ros::WallTime::now() - t0).toSec();
  }

  // ---- realtime: the command out, then the rest of the control period on ROS time
  void realtime_step(double h) {
    geometry_msgs::TwistStamped c;
    c.header.stamp = ros::Time::now();
    c.twist.linear.x = v;
    c.twist.angular.z = w;
    cmd_pub.publish(c);
    if (!ticking) {
      next_tick = ros::Time::now();
      ticking = true;
    }
    next_tick += ros::Duration(h);
    const ros::WallTime waiting = ros::WallTime::now();
    while (true) {
      const ros::Time now = ros::Time::now();
      if (now >= next_tick) {
        const double l = (now - next_tick).toSec();
        late.push_back(l);
        if (l > 5 * std::max(h, 0.01)) {
          ++overruns;
          next_tick = now;  // fell behind: start again from now
        }
        break;
      }
      queue.callAvailable(ros::WallDuration(std::min(0.002, (next_tick - now).toSec())));
      poll();
      check_alive();
      if ((ros::WallTime::now() - waiting).toSec() > opt.timeout)
        fail("ROS time stands still (/use_sim_time is set, but nothing publishes /clock for " + num(opt.timeout) + " s)");
    }
    queue.callAvailable();
    check_alive();
    t += h;
  }
  void check_alive() {
    if ((ros::WallTime::now() - last_pose).toSec() > opt.timeout)
      fail("no message on " + names.pose + " for " + num(opt.timeout) + " s: the robot is lost" + type_note(names.pose, kPoseType));
  }

  // ---- the start of a trial
  void place(const body::Pose& p) {
    PlaceRobot srv;
    srv.request.pose.x = p.x;
    srv.request.pose.y = p.y;
    srv.request.pose.theta = to_miro_heading(p.theta);
    if (!ros::service::waitForService(names.place, ros::Duration(opt.timeout)))
      fail("the service " + names.place + " (revreplay/PlaceRobot) is not offered: a robot that cannot be placed needs --start drive");
    if (!ros::service::call(names.place, srv)) fail("the call of " + names.place + " failed");
    if (!srv.response.success) fail(names.place + " refused the pose: " + srv.response.message);
    if (opt.mode == Mode::lockstep) return request({0, double(ls::kQuery)});
    const long before = poses;  // realtime: the first pose after the placement
    const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(opt.timeout);
    while (poses == before) {
      queue.callAvailable(ros::WallDuration(0.01));
      poll();
      if (ros::WallTime::now() > until) fail("no message on " + names.pose + " after the placement");
    }
    ticking = false;
  }
  // As the published node: to within 2 cm of the start at up to 0.2 m/s, then turn to within
  // 0.05 rad of its heading, stop. The network is frozen meanwhile (the trial has not begun).
  void drive_to(const body::Pose& p, double heading_gain) {
    const double max_s = 120;
    double s = 0;
    auto go = [&](double cv, double cw) {
      v = cv;
      w = cw;
      step(opt.period);
      s += opt.period;
      if (s > max_s) fail("the robot did not reach the start pose within " + num(max_s) + " s of driving");
    };
    for (double d = std::hypot(p.x - pose.x, p.y - pose.y); d > 0.02; d = std::hypot(p.x - pose.x, p.y - pose.y))
      go(std::min(d, 0.2), heading_gain * body::wrap_pi(std::atan2(p.y - pose.y, p.x - pose.x) - pose.theta));
    while (std::fabs(body::wrap_pi(p.theta - pose.theta)) > 0.05) go(0, heading_gain * body::wrap_pi(p.theta - pose.theta));
    go(0, 0);
  }

  void step(double h) {
    if (opt.mode == Mode::lockstep) {
      request({0, double(ls::kStep), v, w, h, snapshot_next ? 1.0 : 0.0});
      snapshot_next = false;
    } else {
      realtime_step(h);
    }
  }

  // A wrong type on a topic shows as silence (roscpp drops the connection): say so when it is so.
  std::string type_note(const std::string& topic, const std::string& want) const {
    const std::string found = topic_type(topic);
    if (found.empty() || found == want) return "";
    return "; topic " + topic + " carries " + found + ", not " + want;
  }
  static std::string num(double v) {
    std::string s = std::to_string(v);
    s.erase(s.find_last_not_of('0') + 1);
    if (!s.empty() && s.back() == '.') s.pop_back();
    return s;
  }
};

namespace {

class RemoteBody final : public body::Body {
 public:
  RemoteBody(Link::Impl& l, const body::BodyConfig& cfg) : l_(l), cfg_(cfg) {}
  void reset(const body::Pose& p) override {
    l_.v = l_.w = 0;
    if (l_.opt.start == Start::place) l_.place(p);
    else l_.drive_to(p, 1.0);
  }
  void command(double v, double omega) override {
    l_.v = v;
    l_.w = omega;
  }
  void step(double dt) override {
    if (dt > 0) l_.step(dt);
  }
  double time() const override { return l_.t; }
  body::Pose pose() const override { return l_.pose; }
  body::Twist twist() const override { return l_.twist; }
  double sonar() const override { return std::clamp(l_.sonar, 0.0, cfg_.sonar_max); }
  bool wall_contact() const override { return l_.contact; }
  // The exact clock's snapshots stay on the robot: a token names the step that keeps one.
  std::vector<double> save() const override {
    if (l_.opt.mode != Mode::lockstep) throw std::logic_error("a real-time robot cannot be rolled back");
    l_.snapshot_next = true;
    return {ls::kTokenTag, double(l_.seq + 1)};
  }
  void restore(const std::vector<double>& s) override {
    if (s.size() != 2 || s[0] != ls::kTokenTag) throw std::invalid_argument("remote body: restore() given a state it did not save");
    l_.request({0, double(ls::kRestore), s[1]});
  }
  std::string name() const override { return "ros:" + l_.names.robot; }

 private:
  Link::Impl& l_;
  const body::BodyConfig cfg_;
};

}  // namespace

Link::Link(const LinkOptions& o, std::atomic<bool>& stop) : impl_(std::make_unique<Impl>(o, stop)) {
  Impl& l = *impl_;
  const ros::TransportHints fast = ros::TransportHints().tcpNoDelay();
  if (o.mode == Mode::lockstep) {
    l.step_pub = l.nh.advertise<std_msgs::Float64MultiArray>(l.names.step, 1000);
    l.state_sub = l.nh.subscribe(l.names.state, 1000, &Impl::on_state, &l, fast);
  } else {
    l.cmd_pub = l.nh.advertise<geometry_msgs::TwistStamped>(l.names.cmd_vel, 10);
    l.pose_sub = l.nh.subscribe(l.names.pose, 10, &Impl::on_pose, &l, fast);
    l.sonar_sub = l.nh.subscribe(l.names.sonar, 10, &Impl::on_sonar, &l, fast);
    if (o.reward_topic) l.reward_sub = l.nh.subscribe(l.names.reward, 10, &Impl::on_reward, &l, fast);
  }
}

Link::~Link() = default;

void Link::connect() {
  Impl& l = *impl_;
  const ros::WallTime until = ros::WallTime::now() + ros::WallDuration(l.opt.timeout);
  auto wait = [&](auto ready, const std::string& what) {
    while (!ready()) {
      if (interrupt::flag().load()) throw interrupt::interrupted();
      if (ros::WallTime::now() > until)
        throw InputError("no robot under /" + l.names.robot + ": " + what + " within " + Impl::num(l.opt.timeout) +
                         " s (start `revreplay ros-robot" + (l.opt.mode == Mode::lockstep ? " --clock lockstep" : "") +
                         "`, or check --robot-name / MIRO_ROBOT_NAME and ROS_MASTER_URI)");
      l.queue.callAvailable(ros::WallDuration(0.02));
    }
  };
  if (l.opt.mode == Mode::lockstep) {
    wait([&] { return l.state_sub.getNumPublishers() > 0 && l.step_pub.getNumSubscribers() > 0; },
         "nothing publishes " + l.names.state + " and subscribes " + l.names.step);
  } else {
    wait([&] { return l.poses > 0; }, "no message on " + l.names.pose);
    wait([&] { return l.cmd_pub.getNumSubscribers() > 0; }, "nothing subscribes " + l.names.cmd_vel);
  }
}

std::unique_ptr<body::Body> Link::make_body(const body::BodyConfig& cfg) { return std::make_unique<RemoteBody>(*impl_, cfg); }

std::optional<bool> Link::at_goal() {
  if (!impl_->opt.reward_topic) return std::nullopt;
  return impl_->reward != 0;
}

const std::string& Link::failure() const { return impl_->failure; }
const Names& Link::names() const { return impl_->names; }

std::string Link::manifest_json() const {
  const Impl& l = *impl_;
  const bool lock = l.opt.mode == Mode::lockstep;
  io::Json topics;
  if (lock) {
    topics.str(l.names.step, kLockstepType).str(l.names.state, kLockstepType);
  } else {
    topics.str(l.names.cmd_vel, kCmdType).str(l.names.pose, kPoseType).str(l.names.sonar, kSonarType);
    if (l.opt.reward_topic) topics.str(l.names.reward, kRewardType);
  }
  io::Json r;
  r.str("mode", lock ? "lockstep" : "realtime")
      .str("robot", l.names.robot)
      .str("master", ros::master::getURI())
      .str("start", l.opt.start == Start::place ? "place" : "drive")
      .str("reward", l.opt.reward_topic ? "topic" : "pose")
      .raw("topics", topics.dump())
      .str("place_service", l.names.place)
      .num("robot_timeout_s", l.opt.timeout)
      .integer("round_trips", l.round_trips)
      .num("mean_round_trip_s", l.round_trips ? l.round_trip_wall / double(l.round_trips) : 0.0);
  if (!lock) {
    std::vector<double> a;
    for (double x : l.late) a.push_back(std::fabs(x));
    std::sort(a.begin(), a.end());
    double sum = 0, sq = 0;
    for (double x : a) sum += x, sq += x * x;
    const double n = double(a.size());
    io::Json j;
    j.integer("periods", long(a.size()))
        .num("mean_late_s", n > 0 ? sum / n : 0.0)
        .num("rms_late_s", n > 0 ? std::sqrt(sq / n) : 0.0)
        .num("p99_late_s", n > 0 ? a[std::size_t(0.99 * (n - 1))] : 0.0)
        .num("max_late_s", n > 0 ? a.back() : 0.0)
        .integer("overruns", l.overruns)
        .str("clock", ros::Time::isSimTime() ? "simulated (/clock)" : "wall");
    r.raw("jitter", j.dump());
  }
  if (!l.failure.empty()) r.str("failure", l.failure);
  return r.dump();
}

}  // namespace revreplay::roslink
