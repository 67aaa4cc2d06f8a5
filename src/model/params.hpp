// Every parameter of revreplay, declared once (params.cpp): name, default, unit, allowed range
// and one-line meaning. The struct below only holds values; defaults come from the table, so the
// config parser, the manifest and docs/parameters.md all read the same facts.
//
// Paper = Whelan, Prescott & Vasilaki, "A Robotic Model of Hippocampal Reverse Replay for
// Reinforcement Learning" (Tables 1-2). "Published" = the authors' implementation
// (docs/model.md §N1-§N3). Each text/implementation difference is its own switch.
#pragma once

#include <functional>
#include <string>
#include <vector>

#include "integrate/integrator.hpp"

namespace revreplay::model {

// The network's size is a parameter (place.grid_n, action.count); these are its defaults, the
// published network: a 10 x 10 place grid and 72 action cells 5 degrees apart.
inline constexpr int kDefaultGrid = 10;
inline constexpr int kDefaultAction = 72;
// At most this many place->action synapses (place.grid_n^2 x action.count; validate()): the
// CVODE state holds two values per synapse and CVODE keeps ~20 vectors of it (~320 MB a worker).
inline constexpr long kMaxSynapses = 1000000;
inline constexpr int kMaxGrid = 500;      // place.grid_n's bound (500^2 x 4 synapses)
inline constexpr int kMaxAction = 3600;   // action.count's bound (0.1 degree apart)

// docs/model.md §N2 row 1: the sigmoid of the action cells.
enum class Sigmoid { midpoint, literal };
// Row 2: what y is in the eligibility trace during exploration.
enum class ExplorationY { heading, sample };
// Row 3: heading code width, exp(-d^2/theta_d^2) or exp(-d^2/(2 theta_d^2)).
enum class HeadingWidth { theta_d, two_theta_d_sq };
// Row 4: the replay target entering the eligibility: y_replay, or (y_replay - y~).
enum class ReplayTarget { absolute, difference };
// Row 5: weight normalisation: L2 of each place cell's column after every update (negatives
// clipped), or L1 once at the start.
enum class WeightNorm { l2_clip, l1_initial };
// Row 6: learning at the goal: the replay-target rule for the whole reward period (both models),
// or the RL rule with the held action until the injection, then the supervised rule.
enum class GoalRule { target_throughout, rl_then_supervised };
// The wall manoeuvre: the published loop is frozen apart from the R = -1 weight updates (e
// frozen), then resets e and psi; the paper runs every variable throughout with R = -1.
enum class WallNetwork { frozen, running };
// Row 8: what is reset between trials.
enum class TrialReset { psi_elig, all };
// Recurrent weights (docs/model.md §N1): each incoming row normalised to sum 8, or all 1.
enum class RecurrentNorm { row_sum8, unit };
// Euler flavour: the published stepper (docs/model.md §N3) or plain explicit Euler on the RHS.
enum class EulerScheme { published, plain };
// Published loop: decisions every decision.interval of network-iteration time (published) or of
// robot time (differs only when protocol.robot_time_per_iteration != numerics.dt).
enum class DecisionClock { iterations, robot };
// Published loop: the robot during the reward period, stopped at the goal (published) or still
// driving towards its target heading (the place input follows it).
enum class RewardMotion { stopped, driving };
// ODE body: what touches the arena wall, the footprint disc (default) or the chassis box.
enum class WallContact { disc, box };

struct Params {
  // --- place cells (Table 1) ---
  double alpha, epsilon, tau_I, I_place_max, field_width, rate_max;
  double grid_spacing, recurrent_weight;
  int grid_n;        // place cells on an n x n grid (place.grid_n)
  RecurrentNorm recurrent_norm;
  double tau_D, tau_F, U;
  double psi_ss, psi_max, tau_psi, psi_beta, psi_x_half;
  // --- global inhibition (supplementary comparison; off in both presets) ---
  bool inhibition;
  double tau_inh, w_inh;
  // --- action cells (Table 2) ---
  double c1, c2, sigma, theta_d_deg;
  int action_count;  // action cells, 360/count degrees apart (action.count)
  Sigmoid sigmoid;
  HeadingWidth heading_width;
  // --- plasticity ---
  double tau_e, eta, tag;
  ExplorationY exploration_y;
  ReplayTarget replay_target;
  WeightNorm weight_norm;
  GoalRule goal_rule;
  // --- reward, replay and resets ---
  bool replay;
  int replay_mechanism;  // index into model/replay's registry (replay::names())
  int replay_cells;
  double replay_delay, replay_duration, replay_cell_duration, reward_duration, wall_reward_duration;
  bool recurrent_without_replay;
  // replay.disruption: probability that a goal visit's replay is blocked; replay.disruption_trials:
  // the trials it applies to, first..last (1-based, inclusive; last = 0: no upper end).
  double replay_disruption;
  int disruption_first, disruption_last;
  TrialReset trial_reset;
  WallNetwork wall_network;
  // --- task (docs/model.md §N1) ---
  int task_kind;  // index into model/task/registry.cpp's list (task.kind)
  double arena_radius, goal_x, goal_y, goal_half_width;
  double goal_moved_x, goal_moved_y;  // reversal: the goal after trial goal_move_after
  int goal_move_after;
  double start1_x, start1_y, start1_theta, start_x_half, start_y_min, start_y_max;
  double speed, heading_gain, decision_interval, magnitude_threshold;
  double walk_noise, walk_min_gap;
  double sonar_threshold, backup_speed, backup_time, wall_turn_rate, wall_turn_until;
  double timeout, robot_time_per_iteration;
  DecisionClock decision_clock;
  RewardMotion reward_motion;
  // --- robot body (MiRo-e) ---
  double body_mass, wheel_track, wheel_diameter, max_wheel_speed, sonar_offset, sonar_max;
  double physics_dt;
  int body_model;  // index into body/registry.cpp's list (body.model)
  WallContact wall_contact;
  // --- numerics ---
  int integrator;  // index into integrate/registry.cpp's list (numerics.integrator)
  EulerScheme euler_scheme;
  integrate::Method method;
  integrate::Precond precond;
  double dt, rtol, atol, max_step;
  int max_steps, max_order;
};

// The network's size: place cells, grid side, action cells, synapses.
inline int place_count(const Params& p) { return p.grid_n * p.grid_n; }
inline int synapse_count(const Params& p) { return p.grid_n * p.grid_n * p.action_count; }
// The place-field geometry of the arena and grid (docs/model.md §N1): s = (arena.radius / 1 m)
// (10 / place.grid_n); the effective spacing and width are place.grid_spacing s and
// place.field_width s. Exactly 1 (and today's numbers) at the defaults.
double geometry_scale(const Params& p);
double effective_spacing(const Params& p);
double effective_field_width(const Params& p);

// trials: a range of trials (1-based, inclusive), written "all", "N", "N-M", "N-" or "-M"; its
// numeric value (set/get, parse_value) is first * kTrialCode + last (last = 0: no upper end).
enum class Kind { real, integer, boolean, choice, trials };
inline constexpr int kMaxTrial = 1000000;
inline constexpr double kTrialCode = 1048576.0;  // > kMaxTrial: both ends exact in one double

struct ParamSpec {
  std::string key;    // "section.name", as in the .ini files and --set
  Kind kind;
  std::string unit;   // "s", "Hz", "" ...
  double def;         // default (index into choices for Kind::choice; 0/1 for booleans)
  double lo, hi;      // allowed range, inclusive unless lo_open
  bool lo_open;
  std::vector<std::string> choices;
  std::string doc;
  std::function<void(Params&, double)> set;
  std::function<double(const Params&)> get;
};

// The table, in declaration order.
const std::vector<ParamSpec>& param_table();
const ParamSpec* find_param(const std::string& key);
Params default_params();

// Text form of one parameter's value, as it would be written in an .ini file.
std::string format_value(const ParamSpec& spec, const Params& p);
// The allowed range or choices, for error messages and docs: "(0, 1000]", "midpoint|literal".
std::string allowed_text(const ParamSpec& spec);

// Parse `text` for `spec` into a numeric value (choice index, 0/1, number), checking the range.
// Throws revreplay::InputError naming `where`, the key, the value and the allowed range.
double parse_value(const ParamSpec& spec, const std::string& text, const std::string& where);

// The published 10 ms loop (docs/model.md §N3, §N8): numerics.integrator = euler with
// numerics.euler_scheme = published. Everything that asks "is this the published loop?" asks this.
bool published_loop(const Params& p);

// Checks that need more than one parameter (e.g. start box inside the arena). Throws InputError.
void validate(const Params& p);

// Markdown table of every parameter (docs/parameters.md is generated from this).
std::string parameters_markdown();

}  // namespace revreplay::model
