// The embodied task (paper "Implementation", docs/model.md §N1, §N8): one experiment = a network
// with new random weights learning over successive trials to find the hidden goal square.
//
// One loop (closed_loop.cpp: drive) on one of two clocks, chosen by the integrator:
//   counted (integrator euler, scheme published): the published 10 ms loop of docs/model.md
//     §N8.1 - goal test, timeout test, sonar test, network step on the current pose, decision if
//     due, move. The network clock counts 0.01 s per iteration; the body advances
//     protocol.robot_time_per_iteration per iteration. Trial time = exploration iterations x dt.
//   exact (CVODE, or plain Euler): one clock. The body runs ahead to the next decision;
//     its pose and twist at every physics step make a C^1 Hermite path that drives the network.
//     Goal entry and the sonar threshold are located exactly on that path (a Lipschitz-bounded
//     scan, then bisection: no event can be stepped over), the body is rolled back to the event
//     time, and the network is integrated to exactly that time. Trial time = exploration time
//     (wall manoeuvres and reward periods excluded), in robot seconds.
//
// The rules of a trial (test order, time-out, wall streak, manoeuvre, goal events, replay
// counting) are sim/episode.hpp's, for both; the engines are sim/engine.hpp's.
// Random streams: (seed, condition, experiment, purpose) only (the table: sim/rng.hpp), so
// results do not depend on the thread count or on which experiments run first.
#pragma once

#include <atomic>
#include <cstdint>
#include <limits>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "body/body.hpp"
#include "model/network.hpp"
#include "model/task/kind.hpp"

namespace revreplay::sim {

struct TrialRecord {
  int experiment = 0;
  int trial = 0;                        // 1-based
  double time_to_goal = 0;              // s (timeout value if timed out)
  bool timed_out = false;
  int wall_hits = 0;
  double random_walk_fraction = 0;      // of the trial's decisions
  double mean_action_magnitude = 0;     // mean |population vector of y~| at decisions
  int replays = 0;                      // replay injections
  double robot_time = 0;                // s of robot (body) time in exploration
  // Diagnostic: seconds of the trial covered by 2 s windows in which the robot moved less than
  // 10 % of the distance its commands asked for (pinned against the wall); 0 in a healthy trial.
  double pinned_s = 0;
  double goal_x = 0, goal_y = 0;        // m: the centre of the trial's goal square (the task's, Task::goal)
  int replays_disrupted = 0;            // goal visits whose replay was disrupted (replay.disruption)
};

// An outside robot (src/ros/: a robot over ROS) in place of body.model's body: the closed loop
// and its clocks are unchanged; only where the body's pose, sonar and motion come from differs.
class RobotLink {
 public:
  virtual ~RobotLink() = default;
  // The experiment's body (made once per experiment, before its first trial).
  virtual std::unique_ptr<body::Body> make_body(const body::BodyConfig& cfg) = 0;
  // The robot's own goal signal now (a reward topic), for the counted clock's goal test; nullopt:
  // the task's test on the pose (always, on the exact clock).
  virtual std::optional<bool> at_goal() { return std::nullopt; }
};

struct ExperimentSpec {
  int index = 0;                 // experiment number k (0-based)
  std::uint64_t seed = 1;
  std::uint64_t condition = 0;   // sweep condition id (0 for `run`): decision noise
  std::uint64_t shared_condition = 0;  // initial weights and start poses (paired sweeps: one for all)
  int trials = 20;
  const std::vector<double>* initial_weights = nullptr;  // column-major A x N (checked against the network); null: from the seed
  RobotLink* robot = nullptr;    // not owned; null: the registered body of body.model
};

// One activity sample (ExperimentObserver::activity): the network as it is at time t.
struct ActivitySample {
  double t = 0;                 // experiment clock (robot seconds, continuing across trials)
  body::Pose pose;
  int reward = 0;               // 0 exploring, +1 reward period at the goal, -1 wall manoeuvre
  const double* rates = nullptr;  // (N) place-cell rates x, Hz
  double action_angle = 0;      // population vector of the noise-free action means y~ (rad, [0, 2pi))
  double action_magnitude = 0;
};

// A decision point (ExperimentObserver::decide): what the network chose, and where.
struct DecisionPoint {
  double t = 0;              // experiment clock
  double explore_time = 0;   // the trial's clock (exploration time so far)
  body::Pose pose;
  const double* rates = nullptr;  // (N) place-cell rates, Hz
  double network_target = 0;      // the target heading the network (or its random walk) chose, rad
  double network_magnitude = 0;   // |population vector of y~|
  bool random_walk = false;       // the semi-random walk chose it
};

// Receives what an experiment produces, as it happens (called from the experiment's thread).
class ExperimentObserver {
 public:
  virtual ~ExperimentObserver() = default;
  virtual void trial_start(const ExperimentSpec&, int /*trial*/, const double* /*W*/) {}
  virtual void trial_done(const ExperimentSpec&, const TrialRecord&, const double* /*W*/) {}
  // Pose samples (every 10 ms of robot time) while recording is wanted.
  virtual bool wants_poses() const { return false; }
  virtual void pose(const ExperimentSpec&, int /*trial*/, double /*t*/, const body::Pose&, int /*reward*/) {}
  virtual void event(const ExperimentSpec&, int /*trial*/, double /*t*/, const std::string& /*name*/) {}
  // Activity samples every activity_interval() seconds of the experiment clock, in every phase,
  // when it is > 0. The published loop samples the state after the iteration whose robot clock
  // reaches the sample time, and plain Euler interpolates inside its fixed steps: both give
  // bit-identical results with and without recording. CVODE returns at every sample time by
  // interpolation, but its event location then searches shorter intervals, so event times (and
  // through them the results) move within the solver's tolerance: a recorded CVODE run agrees
  // with an unrecorded one to about rtol, not to the bit (docs/cli.md, --record-activity).
  virtual double activity_interval() const { return 0; }
  // Decisions, when wants_decisions(): called at every decision after the network has chosen
  // (its random draws are made either way); a finite return value replaces the target heading
  // (an outside agent steering the robot), NaN keeps the network's. The eligibility follows
  // the heading actually taken (learn.exploration_y = heading) or the network's sampled y.
  virtual bool wants_decisions() const { return false; }
  virtual double decide(const ExperimentSpec&, int /*trial*/, const DecisionPoint&) {
    return std::numeric_limits<double>::quiet_NaN();
  }
  // An outside agent's say over a trial (only when wants_decisions()): before trial n, `start`
  // is its start pose (drawn from the start stream either way) and `goal` the task's goal for
  // it; the observer may replace the start, and returning true replaces the goal from trial n
  // on. After each decide(), true abandons the trial there (as a time-out does: psi and e reset,
  // event "abandoned", recorded as timed out).
  virtual bool setup_trial(const ExperimentSpec&, int /*trial*/, body::Pose& /*start*/, model::task::GoalRegion& /*goal*/) {
    return false;
  }
  virtual bool abandon_trial() { return false; }
  virtual void activity(const ExperimentSpec&, int /*trial*/, const ActivitySample&) {}
};

struct ExperimentResult {
  std::vector<TrialRecord> trials;
  bool interrupted = false;
  double simulated_seconds = 0;  // robot seconds, all phases
  std::vector<double> W_final;
};

// Runs one experiment. `stop` (optional) is polled between iterations: when set, the experiment
// returns early with interrupted = true. Throws NumericalError on integration failure.
ExperimentResult run_experiment(const model::Params& p, const ExperimentSpec& spec, ExperimentObserver* obs = nullptr,
                                const std::atomic<bool>* stop = nullptr);

// The arena, goals, start poses and timeout of each trial: sim/task.hpp.
body::BodyConfig body_config(const model::Params& p);

}  // namespace revreplay::sim
