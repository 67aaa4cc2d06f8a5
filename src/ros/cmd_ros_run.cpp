// revreplay ros-run: the network on a ROS robot (ros/remote_body.hpp). Every option of `run`; the
// same output directory (trials.csv, parts/, provenance.json, recordings, manifest.json with a
// "ros" object: mode, topics, control period jitter); one robot, so one experiment at a time.
// A lost robot, a wrong message type or Ctrl-C stops the run with a message naming the topic;
// the finished trials are kept (those of the unfinished experiment too) and the manifest says
// "interrupted": true.
#include <ros/ros.h>

#include <atomic>
#include <chrono>
#include <iostream>
#include <thread>

#include "cli/common.hpp"
#include "cli/run.hpp"
#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "experiment/runner.hpp"
#include "io/manifest.hpp"
#include "ros/link.hpp"
#include "ros/remote_body.hpp"
#include "sim/preflight.hpp"

namespace revreplay::roslink {
namespace {

constexpr const char* kUsage =
    "usage: revreplay ros-run --out DIR [--mode lockstep|realtime] [--robot-name miro] [--start place|drive]\n"
    "                         [--reward pose|topic] [--robot-timeout 5] [every option of `revreplay run`]\n"
    "\n"
    "Runs the network on a ROS robot under /<robot-name> (default $MIRO_ROBOT_NAME, else miro) and writes\n"
    "the output directory of `revreplay run`. --mode lockstep (with `revreplay ros-robot --clock lockstep`)\n"
    "reproduces `revreplay run` with the same options byte for byte; --mode realtime drives any robot with\n"
    "the published node's topics (the counted clock only: --integrator euler, the published scheme).\n"
    "A robot silent for --robot-timeout seconds stops the run: the finished trials are kept (docs/ros.md).";

po::options_description ros_run_options() {
  po::options_description desc = cli::run_options();
  po::options_description ros("ros-run options");
  ros.add_options()
      ("mode", po::value<std::string>()->default_value("lockstep"), "lockstep (ros-robot --clock lockstep) | realtime")
      ("robot-name", po::value<std::string>(), "the robot's name: topics under /<name> (default $MIRO_ROBOT_NAME, else miro)")
      ("start", po::value<std::string>()->default_value("place"), "a trial starts by the sim/place service (place) or by driving there (drive)")
      ("reward", po::value<std::string>()->default_value("pose"), "the goal test: from the pose and the task (pose) or from reward_value (topic, realtime)")
      ("robot-timeout", po::value<double>()->default_value(5.0), "seconds without a reply or a pose before the robot counts as lost");
  desc.add(ros);
  return desc;
}

LinkOptions link_options(const po::variables_map& vm, const model::Params& p) {
  LinkOptions o;
  o.robot = robot_name(vm.count("robot-name") ? vm["robot-name"].as<std::string>() : "");
  const std::string mode = vm["mode"].as<std::string>(), start = vm["start"].as<std::string>(),
                    reward = vm["reward"].as<std::string>();
  if (mode != "lockstep" && mode != "realtime") throw InputError("--mode '" + shown(mode) + "' is not one of lockstep|realtime");
  if (start != "place" && start != "drive") throw InputError("--start '" + shown(start) + "' is not one of place|drive");
  if (reward != "pose" && reward != "topic") throw InputError("--reward '" + shown(reward) + "' is not one of pose|topic");
  o.mode = mode == "lockstep" ? Mode::lockstep : Mode::realtime;
  o.start = start == "place" ? Start::place : Start::drive;
  o.reward_topic = reward == "topic";
  o.timeout = vm["robot-timeout"].as<double>();
  o.period = p.robot_time_per_iteration;
  if (!(o.timeout >= 0.1 && o.timeout <= 3600)) throw InputError("--robot-timeout must be in [0.1, 3600] s");
  if (o.mode == Mode::realtime && !model::published_loop(p))
    throw InputError("--mode realtime runs the counted clock only (the published 10 ms loop: --integrator euler with "
                     "numerics.scheme = published): the continuous engines run the body ahead of the network and roll it "
                     "back, which only a lockstep simulator can do (--mode lockstep)");
  if (o.reward_topic && o.mode == Mode::lockstep)
    throw InputError("--reward topic reads reward_value, which is not in step with the lockstep protocol; lockstep uses "
                     "--reward pose (the test ros-robot's reward_value makes)");
  if (o.reward_topic && !model::published_loop(p))
    throw InputError("--reward topic needs the counted clock (the exact clock locates the goal on the path)");
  if (o.start == Start::drive && o.mode == Mode::lockstep)
    throw InputError("--start drive moves the robot between trials, which `revreplay run` does not do: lockstep uses --start place");
  return o;
}

// trials.csv: every finished trial, those of an experiment that a stop cut short included.
std::string trials_text(const experiment::RunOutcome& o) {
  std::string text = experiment::trials_header() + "\n";
  for (std::size_t k = 0; k < o.trials.size(); ++k)
    if (o.done[k])
      for (const auto& t : o.trials[k]) text += experiment::trial_line(t) + "\n";
  for (const auto& t : o.partial) text += experiment::trial_line(t) + "\n";
  return text;
}

}  // namespace

int cmd_ros_run(int argc, char** argv) {
  std::map<std::string, std::string> remaps;
  po::variables_map vm;
  if (!parse_options(argc, argv, ros_run_options(), vm, kUsage, remaps)) return 0;
  if (!vm.count("out")) throw InputError("--out is required (see --help)");
  const io::ResolvedConfig rc = cli::resolve_run_model(vm);
  if (vm.count("threads") && vm["threads"].as<int>() != 1)
    throw InputError("--threads " + std::to_string(vm["threads"].as<int>()) + ": one robot runs one experiment at a time (--threads 1)");
  const ThreadCount one{1, "one robot"};
  experiment::RunSpec spec = cli::run_spec(vm, rc, one);
  spec.label = "ros-run: ";
  const LinkOptions lo = link_options(vm, rc.params);
  io::Json inputs;
  cli::add_model_input_digests(vm, inputs);
  if (spec.record_activity) spec.activity_attrs = cli::activity_attributes(argc, argv, rc, spec);
  sim::preflight(rc.params);

  // The robot, before anything is written: a missing master, robot or a wrong type is bad input.
  init(remaps, "revreplay_run", true);
  check_master(lo.timeout);
  const Names names(lo.robot);
  check_types({{names.pose, kPoseType}, {names.sonar, kSonarType}, {names.reward, kRewardType}, {names.cmd_vel, kCmdType},
               {names.step, kLockstepType}, {names.state, kLockstepType}},
              "ros-run");
  std::atomic<bool> stop{false};
  Link link(lo, stop);
  link.connect();
  check_types({{names.pose, kPoseType}, {names.sonar, kSonarType}, {names.reward, kRewardType}}, "ros-run");
  spec.robot = &link;

  const std::unique_ptr<io::OutputDir> dir = cli::claim_output(vm, {"ros-run", cli::model_input_paths(vm), false, true});
  dir->keep_on_failure();
  // Ctrl-C reaches the experiments through the run's own stop flag, which a lost robot sets too.
  std::atomic<bool> watching{true};
  std::thread watcher([&] {
    while (watching.load()) {
      if (interrupt::flag().load()) stop.store(true);
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
  });
  const std::string started = io::now_utc();
  experiment::RunOutcome o;
  try {
    o = experiment::run_experiments(spec, stop);
  } catch (...) {
    watching.store(false);
    watcher.join();
    throw;
  }
  watching.store(false);
  watcher.join();
  o.interrupted = o.interrupted || !link.failure().empty();
  const cli::RunManifest what{argc, argv, rc, spec, one, inputs, started, "ros-run", "ros", link.manifest_json()};
  io::PendingFiles files;
  files.write(spec.out + "/trials.csv", trials_text(o));
  files.write(spec.out + "/manifest.json", cli::run_manifest(what, o));
  const bool clean = !o.interrupted && interrupt::commit();
  files.commit();
  cli::print_outcome(spec, o, "ros-run");
  if (!link.failure().empty()) {
    std::cerr << "revreplay ros-run: error: " << link.failure() << " (" << o.partial.size() + std::size_t(o.completed) * std::size_t(spec.trials)
              << " finished trials kept in " << spec.out << ")\n";
    ros::shutdown();
    return 1;
  }
  ros::shutdown();
  if (!clean) return interrupt::exit_code();
  dir->commit();
  return o.failures.empty() ? 0 : 3;
}

}  // namespace revreplay::roslink
