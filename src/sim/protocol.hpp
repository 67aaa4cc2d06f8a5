// The task protocol of the network (docs/model.md §N3, §N8): one state machine for explore /
// goal / wall / reset / timeout, with its phase table, used by both engines. The engines differ
// only in how they advance the network between the protocol's switches:
//   sim/continuous_engine.hpp the continuous model, integrated by CVODE or plain Euler up to the
//                            exact switch times (the "exact clock" below);
//   sim/published_engine.hpp the published 10 ms iteration (model/published_stepper.hpp),
//                            whose reward period is timed by the published counter t_r (the
//                            "counted clock").
// The protocol owns the phase, what drives the network in it (PhaseDrive), the replay path and
// the replay plan, and the event log; the engines own the numbers (state, tag, place inputs).
//
// Phase table
//   phase         R    lambda    place input               rule                       left by
//   explore       0    0         the pose's                explore (y: heading code   begin_reward, begin_wall
//                                                          or the held decision)      (the loop's goal and sonar
//                                                                                     tests), reset (timeout)
//   goal          +1   lambda_g  the plan's segment while  supervised from the first  the period's end,
//                                one is on, else none      injection (rl_then_        reward.goal_duration
//                                                          supervised) or from the    after the onset: psi, e
//                                                          onset (target_throughout); reset ("reset")
//                                                          else explore with the held y
//   wall_running  -1   0         the pose's                explore                    wall.network = running:
//                                                                                     wall.duration later
//   hold          frozen: nothing moves (entered after the published wall procedure:   end_hold (the manoeuvre's
//                 W flows with e frozen for wall.duration, then psi, e reset,          end)
//                 "wall_reset")
// lambda_g = 1 with replay on (replay.enabled and a mechanism that replays) or
// replay.recurrent_without_replay, else 0. The supervised rule is replay_absolute or
// replay_difference per learn.replay_target.
//
// The replay path: the cells nearest the pose in phases whose place input is the pose (the
// engines sample it: every published iteration; every ContinuousEngine::kPathDt of the continuous
// clock); every psi/eligibility reset starts it afresh. At the reward onset the mechanism
// (model/replay/mechanism.hpp) turns it into the plan of the period.
//
// Goal phase, exact clock (continuous engines): segment k of the plan is on over
// [t_on + start_k, t_on + start_k + length_k); the period ends at t_on + reward.goal_duration.
// next_switch() is the next of these times, switch_at() processes it.
// Goal phase, counted clock (published loop): count() is one reward iteration: t_r += dt
// (accumulated by addition, as published), the injection window start_0 < t_r < end of the plan
// (reverse: the published 1 < t_r < 1.1), inside which the k-th iteration takes the segment under
// start_0 + (k + 1/2) dt; supervised once t_r > start_0; the period ends on the iteration with
// t_r > reward.goal_duration.
//
// Disruption (replay.disruption = p, replay.disruption_trials; docs/model.md, replay disruption):
// at every reward onset one uniform u is drawn from the disruption stream (set_disruption_draws),
// whatever p, the trial or the mechanism; the visit is disrupted when replay is on, its trial is
// in the range and u < p. A disrupted visit keeps its plan and the rule switch at the first
// segment's start (rl_then_supervised); only the injection does not happen (drive().input stays
// Input::none, segment() is -1, no replay_injection_* events, not counted in injections()). The
// exact clock then has no segment edges (nothing changes there), so with the rule applied
// throughout and replay.recurrent_without_replay a disrupted period is the non-replay model's to
// the bit. The trial is
// set_trial()'s (the closed loop's trial); without it (a trace) the k-th reward onset is trial k.
//
// Events (logged with the engine's clock): reward_on, replay_disrupted (at the onset of a
// disrupted visit), replay_injection_start (the first segment), replay_injection_end (the last),
// reset, wall, wall_reset, wall_end, timeout, stuck_at_wall.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>
#include <vector>

#include "model/network.hpp"
#include "model/replay/mechanism.hpp"

namespace revreplay::sim {

enum class Phase { explore, goal, wall_running, hold };
const char* phase_name(Phase p);

// A clock has reached a switch time (to round-off: 1e-12 relative, or absolute below 1 s). The
// exact clock's switches and the continuous engine's integration targets use this one test.
inline bool reached(double t, double target) { return t >= target - 1e-12 * std::max(1.0, std::fabs(target)); }

// What the place cells receive as external input in a phase.
enum class Input { pose, none, segment };

// The drive of the current phase segment (piecewise constant between switches).
struct PhaseDrive {
  double reward = 0;  // R
  double lambda = 0;  // recurrent gate
  Input input = Input::pose;
  model::Rule rule = model::Rule::explore;
  bool frozen = false;  // hold
};

struct EngineEvent {
  double t;
  std::string name;
};

// The transitions a reward signal asks for (a trajectory's reward column: +1 at the goal, -1 at
// a wall, 0 exploring), in this order: end_hold, then begin_wall or begin_reward.
struct SignalActions {
  bool end_hold = false, begin_wall = false, begin_reward = false;
};

class Protocol {
 public:
  explicit Protocol(const model::Params& p);
  Protocol(const Protocol&) = delete;
  Protocol& operator=(const Protocol&) = delete;

  Phase phase() const { return phase_; }
  const PhaseDrive& drive() const { return drive_; }
  // The replay mechanism's random stream (replay.mechanism = shuffled); not owned.
  void set_replay_draws(model::replay::Draws* draws) { draws_ = draws; }
  // The disruption's random stream (one uniform per reward onset); not owned. Without one no
  // visit is disrupted.
  void set_disruption_draws(model::replay::Draws* draws) { disruption_draws_ = draws; }
  // The trial of the next reward onsets (1-based; 0: number them by the onsets).
  void set_trial(int trial) { trial_ = trial; }
  bool disrupted() const { return disrupted_; }  // the last reward onset's visit

  // ---- the replay path and plan
  void visit(int cell) { path_.visit(cell); }
  void clear_path() { path_.clear(); }
  const model::replay::Path& path() const { return path_; }
  const model::replay::Plan& plan() const { return plan_; }  // of the last reward onset
  // The plan segment the network receives now (drive().input == Input::segment), or -1.
  int segment() const { return drive_.input == Input::segment ? seg_ : -1; }

  // ---- transitions (t: the engine's clock, for the log)
  void begin_reward(double t);  // explore (or wall_running) -> goal; the plan from the path
  // -> wall_running (wall.network = running) or hold; the engine then applies the published
  // wall procedure and reports its reset (reset(t, "wall_reset")).
  void begin_wall(double t);
  void end_hold(double t);  // hold -> explore
  // The engine has reset psi and e: the path starts afresh; `why` is logged (nullptr: nothing).
  // The phase is unchanged (the goal phase ends by its own clock, hold by end_hold).
  void reset(double t, const char* why);
  void trial_reset();  // -> explore, the path cleared, nothing logged
  SignalActions on_signal(int reward) const;

  // ---- exact clock
  enum class Switch { segment, period_end, wall_end };
  // The next time the drive changes by the protocol's own clock (inf: none), from time `now`.
  double next_switch(double now) const;
  // Processes the switch due at t (== next_switch()); the goal phase's end leaves the phase
  // explore, and the engine resets psi and e.
  Switch switch_at(double t);

  // ---- counted clock
  struct Count {
    bool window = false;  // inside the injection window start_0 < t_r < end of the plan
    int segment = -1;     // the plan segment injected on this iteration, or -1
    model::Rule rule = model::Rule::explore;
    bool ends = false;  // the period's last iteration: the phase is explore after it
  };
  Count count(double t);  // one reward iteration

  // ---- the log and its tallies
  std::vector<EngineEvent>& events() { return events_; }
  long injections() const { return injections_; }  // replays begun (first segments)
  long disruptions() const { return disruptions_; }  // visits whose replay was disrupted
  long periods() const { return periods_; }        // reward periods ended

 private:
  void log(double t, const char* name) { events_.push_back({t, name}); }
  void set_explore();
  model::Rule supervised_rule() const;
  void schedule_segment();
  void begin_segment(double t);
  void end_segment(double t);
  // The goal phase's steps, the same on both clocks: the rule (the supervised one throughout, or
  // once the injection has begun), the injection's start (logged, counted) and end (logged), the
  // period's end (counted).
  model::Rule goal_rule(bool injection_begun) const;
  void injection_started(double t);
  void injection_ended(double t) { log(t, "replay_injection_end"); }
  void period_ended();
  void decide_disruption();  // at begin_reward, after the plan

  const model::Params& p_;
  const model::replay::Mechanism& mech_;
  const bool replay_on_;
  const double lambda_goal_;
  model::replay::Draws* draws_ = nullptr;
  model::replay::Draws* disruption_draws_ = nullptr;
  int trial_ = 0;
  long onsets_ = 0;
  bool disrupted_ = false;
  Phase phase_ = Phase::explore;
  PhaseDrive drive_;
  model::replay::Path path_;
  model::replay::Plan plan_;
  int seg_ = 0;
  bool injecting_ = false;
  // Exact clock: the onset, the current segment's window, the period's (or wall's) end.
  static constexpr double kInf = std::numeric_limits<double>::infinity();
  double t_on_ = 0, t_inj_on_ = kInf, t_inj_off_ = kInf, t_end_ = kInf;
  // Counted clock: t_r and the iterations of the injection window so far.
  double t_r_ = 0;
  long window_k_ = 0;
  std::vector<EngineEvent> events_;
  long injections_ = 0, periods_ = 0, disruptions_ = 0;
};

}  // namespace revreplay::sim
