// The trial protocol of the closed loop (docs/model.md §N8): the rules of one trial, in one place
// for both clocks of the loop (sim/closed_loop.cpp: the counted 10 ms clock of the published
// loop, the exact event-located clock of the continuous one). Beside it, sim/protocol.hpp is the
// network's side of the same task (the phases, their drive, the replay plan).
//   test order   goal (on the robot centre; it wins over a wall), then the time-out, then the
//                sonar (first())
//   time-out     the trial's exploration time reaches task.timeout: psi, e reset ("timeout"), the
//                trial recorded as timed out, with the time-out as its time
//   wall streak  more than kMaxWallStreak wall detections with no exploration in between: the
//                robot cannot leave the wall, the trial is given up as timed out ("stuck_at_wall")
//   manoeuvre    back up, then turn anticlockwise until wall.turn_until (Manoeuvre)
//   after a wall the target heading is the robot's new heading (§N8.4)
//   goal         the "goal" event, then the reward period; its replay injections are counted
//   goal moved   "goal_moved" at the start of the first trial whose goal differs from trial 1's
//   decisions    the random-walk fraction and mean magnitude; an outside agent's target heading
//   pinning      the union of 2 s windows in which the robot moved less than 10 % of its commands
// Each clock says only when these apply (what "exploration" and "at the same time" mean on it).
#pragma once

#include <atomic>
#include <vector>

#include "body/body.hpp"
#include "model/params.hpp"
#include "sim/closed_loop.hpp"
#include "sim/decision.hpp"
#include "sim/engine.hpp"
#include "sim/task.hpp"

namespace revreplay::sim {

// The pinning diagnostic: fed the body's motion piece by piece (duration, commanded speed,
// distance actually moved), it reports the union of the 2 s windows in which the robot moved
// less than 10 % of its commanded distance.
class PinDetector {
 public:
  static constexpr double kWindow = 2.0, kFraction = 0.1;
  void reset();
  // One piece ending at time t; returns true when a new pinned episode starts with it.
  bool add(double t, double dt, double commanded_speed, double moved);
  double pinned_seconds() const { return pinned_; }

 private:
  struct Piece {
    double t0, t1, cmd, moved;
  };
  std::vector<Piece> pieces_;  // the last kWindow seconds (oldest first from head_)
  std::size_t head_ = 0;
  double t_first_ = -1, cmd_ = 0, moved_ = 0, pinned_ = 0, pinned_until_ = -1e300;
  bool in_episode_ = false;
};

// The wall manoeuvre's commands: back up, then turn anticlockwise (docs/model.md §N1).
struct Manoeuvre {
  double backup_time, turn_until, backup_speed, turn_rate;
  explicit Manoeuvre(const model::Params& p);
  // Command at time s after the detection, and the time of the next command change.
  void command(double s, double& v, double& w, double& next) const;
  double speed_at(double s) const;  // the commanded forward speed (for the pinning diagnostic)
};

// The heading controller: omega = robot.heading_gain wrap(target - theta).
double heading_command(const model::Params& p, double target, double theta);

class Episode {
 public:
  // Wall detections in a row without exploration in between before the trial is given up.
  static constexpr int kMaxWallStreak = 50;

  enum class Test { none, goal, timeout, wall };
  // The test order: the first of the tests that hold.
  static Test first(bool goal, bool timed_out, bool wall) {
    return goal ? Test::goal : timed_out ? Test::timeout : wall ? Test::wall : Test::none;
  }

  Episode(const model::Params& p, const ExperimentSpec& spec, ExperimentObserver* obs, const Task& task);

  // A new trial at experiment time t: the record, the goal_moved event, the target (the start
  // heading). Then, once the engine is ready for it, start(): the decision clock, trial_start.
  void begin(int trial, double t, const body::Pose& start);
  void start(DecisionMaker& dm, const double* W);
  int trial() const { return rec_.trial; }
  double target() const { return target_; }

  // Exploration happened since the last wall detection (the streak starts again).
  void explored() { streak_ = 0; }
  // A wall detected: true when the manoeuvre follows (a wall hit); false when the trial is given
  // up (stuck_at_wall: the engine's psi and e reset, the trial timed out).
  bool wall(Engine& eng);
  // After the manoeuvre: the target is the new heading.
  void after_wall(double heading) { target_ = heading; }
  // The time-out: psi and e reset, the trial timed out.
  void time_out(Engine& eng);
  // An outside agent abandoned the trial at its last decision (steer()): as a time-out, with the
  // event "abandoned".
  bool abandoned() const { return abandoned_; }
  void abandon(Engine& eng);
  // The goal at time t: the event; then the reward period, whose injections reward_done counts.
  void goal(double t, const Engine& eng);
  void reward_done(const Engine& eng) {
    rec_.replays += int(eng.protocol().injections() - injections_);
    rec_.replays_disrupted += int(eng.protocol().disruptions() - disruptions_);
  }

  // A decision: its statistics and the target. When an outside agent steers (steered()), steer()
  // shows it the decision point and takes its target heading (NaN: the network's).
  void decide(const Decision& d);
  bool steered() const { return obs_ && obs_->wants_decisions(); }
  void steer(const DecisionPoint& point);
  // The body moved `moved` metres in h seconds ending at t, commanded at `speed`.
  void moved(double t, double h, double speed, double moved);
  // The engine's events (its protocol's log) to the observer, then cleared.
  void forward(std::vector<EngineEvent>& events) const;

  // The finished trial: explore_time seconds of exploration on the trial's clock, robot_time of
  // robot exploration.
  const TrialRecord& finish(double explore_time, double robot_time);

 private:
  struct Stats {
    int n = 0, walk = 0;
    double magnitude = 0;
  };

  const model::Params& p_;
  const ExperimentSpec& spec_;
  ExperimentObserver* obs_;
  const Task& task_;
  TrialRecord rec_;
  Stats ds_;
  PinDetector pins_;
  double target_ = 0;
  int streak_ = 0;
  long injections_ = 0, disruptions_ = 0;
  bool abandoned_ = false;
};

}  // namespace revreplay::sim
