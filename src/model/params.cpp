// The parameter table: the one place where each parameter's default, unit, range and meaning are
// declared. Defaults are those of the `reference` preset (the published implementation);
// models/paper.ini switches to the paper's text.
#include "model/params.hpp"

#include <charconv>
#include <cmath>
#include <numbers>
#include <sstream>
#include <utility>

#include "body/registry.hpp"
#include "common/errors.hpp"
#include "common/number.hpp"
#include "integrate/registry.hpp"
#include "model/replay/mechanism.hpp"
#include "model/task/kind.hpp"

namespace revreplay::model {
namespace {

constexpr double kInf = 1e300;
// At most this many fixed steps in one trial's time-out (validate()): ~20 min of one core.
constexpr double kMaxStepsPerTrial = 1e9;

template <class T>
ParamSpec real(T Params::*m, std::string key, double def, std::string unit, double lo, double hi,
               bool lo_open, std::string doc) {
  return {std::move(key), Kind::real, std::move(unit), def, lo, hi, lo_open, {}, std::move(doc),
          [m](Params& p, double v) { p.*m = v; }, [m](const Params& p) { return p.*m; }};
}

ParamSpec integer(int Params::*m, std::string key, int def, std::string unit, int lo, int hi,
                  std::string doc) {
  return {std::move(key), Kind::integer, std::move(unit), double(def), double(lo), double(hi),
          false, {}, std::move(doc),
          [m](Params& p, double v) { p.*m = int(v); },
          [m](const Params& p) { return double(p.*m); }};
}

ParamSpec boolean(bool Params::*m, std::string key, bool def, std::string doc) {
  return {std::move(key), Kind::boolean, "", def ? 1.0 : 0.0, 0, 1, false, {"false", "true"},
          std::move(doc), [m](Params& p, double v) { p.*m = v != 0.0; },
          [m](const Params& p) { return p.*m ? 1.0 : 0.0; }};
}

template <class E>
ParamSpec choice(E Params::*m, std::string key, E def, std::vector<std::string> choices,
                 std::string doc) {
  return {std::move(key), Kind::choice, "", double(int(def)), 0, double(choices.size() - 1),
          false, std::move(choices), std::move(doc),
          [m](Params& p, double v) { p.*m = E(int(v)); },
          [m](const Params& p) { return double(int(p.*m)); }};
}

// Kind::trials' number: first * kTrialCode + last (last = 0: no upper end), and back.
double trial_code(long first, long last) { return double(first) * kTrialCode + double(last); }
std::pair<long, long> trial_range(double v) {
  const long first = long(std::floor(v / kTrialCode));
  return {first, long(v - double(first) * kTrialCode)};
}

// A range of trials behind one key (Kind::trials): the two ends of Params, coded in one number.
ParamSpec trials(int Params::*first, int Params::*last, std::string key, std::string doc) {
  return {std::move(key), Kind::trials, "", trial_code(1, 0), 0, 0, false, {}, std::move(doc),
          [first, last](Params& p, double v) {
            const auto [a, b] = trial_range(v);
            p.*first = int(a);
            p.*last = int(b);
          },
          [first, last](const Params& p) { return trial_code(p.*first, p.*last); }};
}

std::vector<ParamSpec> build_table() {
  using P = Params;
  const double two_pi = 2.0 * std::numbers::pi;
  return {
      // ---- place cells: paper Table 1, eqs. (place cell dynamics), (rate), (place input)
      real(&P::alpha, "place.alpha", 1.0, "Hz/A", 0, 1e4, false, "rate gain alpha: x' = alpha (I - epsilon)"),
      real(&P::epsilon, "place.epsilon", 2.0, "A", -1e4, 1e4, false, "rate threshold epsilon"),
      real(&P::tau_I, "place.tau_I", 0.05, "s", 0, 1e3, true, "time constant of the place-cell activity I"),
      real(&P::I_place_max, "place.I_max", 50.0, "A", 0, 1e5, false, "peak place-specific input I^p_max"),
      real(&P::field_width, "place.field_width", 0.1, "m", 0, 10, true, "place-field width d in the reference 1 m arena with the 10 x 10 grid; the field width used is d s, s = (arena.radius / 1 m) (10 / place.grid_n)"),
      real(&P::rate_max, "place.rate_max", 100.0, "Hz", 0, 1e5, true, "upper bound of the rectified rate x"),
      real(&P::grid_spacing, "place.grid_spacing", 0.2, "m", 0, 10, true, "spacing of the place-field grid (centred on the origin) in the reference 1 m arena with the 10 x 10 grid; the spacing used is this times s = (arena.radius / 1 m) (10 / place.grid_n)"),
      integer(&P::grid_n, "place.grid_n", kDefaultGrid, "", 2, kMaxGrid,
              "place cells on an n x n grid (cell k = row n + col); with action.count at most 1,000,000 synapses n^2 x count (the CVODE state holds 2 values per synapse, ~20 vectors of it: ~320 MB a worker)"),
      real(&P::recurrent_weight, "place.recurrent_weight", 1.0, "", 0, 1e3, false, "recurrent place-place weight w^place before normalisation"),
      choice(&P::recurrent_norm, "place.recurrent_norm", RecurrentNorm::row_sum8, {"row_sum8", "unit"},
             "recurrent rows: each cell's incoming weights scaled to sum 8 (published) or left at w^place (paper)"),
      real(&P::tau_D, "stp.tau_D", 1.5, "s", 0, 1e4, true, "short-term depression time constant tau_STD"),
      real(&P::tau_F, "stp.tau_F", 1.0, "s", 0, 1e4, true, "short-term facilitation time constant tau_STF"),
      real(&P::U, "stp.U", 0.6, "", 0, 1, false, "facilitation baseline U"),
      real(&P::psi_ss, "psi.ss", 0.1, "", 0, 100, false, "intrinsic plasticity resting value psi_ss (also its reset value)"),
      real(&P::psi_max, "psi.max", 4.0, "", 0, 100, false, "intrinsic plasticity ceiling psi_max"),
      real(&P::tau_psi, "psi.tau", 10.0, "s", 0, 1e4, true, "intrinsic plasticity time constant tau_psi"),
      real(&P::psi_beta, "psi.beta", 1.0, "1/Hz", 0, 1e3, false, "slope beta of the intrinsic plasticity sigmoid"),
      real(&P::psi_x_half, "psi.x_half", 10.0, "Hz", -1e4, 1e4, false, "midpoint x_psi of the intrinsic plasticity sigmoid"),
      // ---- global inhibition (supplementary comparison; an assumption, see docs/model.md)
      boolean(&P::inhibition, "inhibition.enabled", false, "add a global inhibitory variable acting on all place cells"),
      real(&P::tau_inh, "inhibition.tau", 0.05, "s", 0, 1e3, true, "time constant of the global inhibition"),
      real(&P::w_inh, "inhibition.weight", 0.1, "A/Hz", 0, 1e3, false, "inhibition drive per Hz of summed place-cell rate"),
      // ---- action cells: paper Table 2, eqs. (sigmoid), (heading code)
      real(&P::c1, "action.c1", 0.1, "", 0, 1e3, true, "sigmoid slope c1"),
      real(&P::c2, "action.c2", 20.0, "", -1e4, 1e4, false, "sigmoid offset c2"),
      real(&P::sigma, "action.sigma", 0.1, "", 0, 100, true, "action noise s.d. sigma"),
      real(&P::theta_d_deg, "action.theta_d", 10.0, "deg", 0, 360, true, "heading-code width theta_d"),
      integer(&P::action_count, "action.count", kDefaultAction, "", 4, kMaxAction,
              "action cells, coding headings 360/count degrees apart; with place.grid_n at most 1,000,000 synapses grid_n^2 x count (the CVODE state holds 2 values per synapse, ~20 vectors of it: ~320 MB a worker)"),
      choice(&P::sigmoid, "action.sigmoid", Sigmoid::midpoint, {"midpoint", "literal"},
             "y~ = 1/(1+exp(-c1 (sum w x - c2))) (midpoint, both presets) or the paper's literal 1/(1+exp(-c1 sum w x - c2))"),
      choice(&P::heading_width, "action.heading_width", HeadingWidth::theta_d, {"theta_d_sq", "two_theta_d_sq"},
             "heading code exp(-d^2/theta_d^2) (published) or exp(-d^2/(2 theta_d^2)) (paper)"),
      // ---- plasticity: eqs. (learning rule), (eligibility trace), (y replay)
      real(&P::tau_e, "learn.tau_e", 1.0, "s", 0, 1e4, true, "eligibility trace time constant tau_e"),
      real(&P::eta, "learn.eta", 0.01, "", 0, 1e6, false, "learning rate eta (weights change at eta/sigma^2 R e)"),
      real(&P::tag, "learn.tag", 0.1, "", 0, 100, false, "synaptic tag size: y_replay uses w + tag sgn(e at reward onset)"),
      choice(&P::exploration_y, "learn.exploration_y", ExplorationY::heading, {"heading", "sample"},
             "y in the eligibility during exploration: heading code of the actual heading (published) or the held decision sample (paper)"),
      choice(&P::replay_target, "learn.replay_target", ReplayTarget::absolute, {"absolute", "difference"},
             "term driving the eligibility at the goal: y_replay (published) or y_replay - y~ (paper)"),
      choice(&P::weight_norm, "learn.weight_norm", WeightNorm::l2_clip, {"l2_clip", "l1_initial"},
             "weights: negatives clipped and each place cell's column L2-normalised after every update (published), or columns divided by their sum once at the start (paper)"),
      choice(&P::goal_rule, "learn.goal_rule", GoalRule::target_throughout, {"target_throughout", "rl_then_supervised"},
             "at the goal: replay-target rule for the whole reward period in both models (published), or RL rule until the injection then the supervised rule, replay model only (paper)"),
      // ---- reward, replay, resets
      boolean(&P::replay, "replay.enabled", true,
              "the replay model: at the goal the place cells receive replay.mechanism's injections (false: the non-replay model)"),
      choice(&P::replay_mechanism, "replay.mechanism", 0, replay::names(),
             replay::documentation() + "; replay.enabled = false overrides every mechanism"),
      real(&P::replay_delay, "replay.delay", 1.0, "s", 0, 1e3, false, "injection start after the reward onset"),
      real(&P::replay_duration, "replay.duration", 0.1, "s", 0, 1e3, true, "reverse: injection duration"),
      integer(&P::replay_cells, "replay.cells", 8, "", 1, replay::Path::kCapacity,
              "forward, shuffled: how many of the last visited cells are replayed (8: the path cells the emergent reverse replay reaches, docs/model.md)"),
      real(&P::replay_cell_duration, "replay.cell_duration", 0.01, "s", 0, 1e3, true,
           "forward, shuffled: injection time per replayed cell (one published iteration; emergent reverse replay: 6-7 ms per cell, docs/model.md)"),
      boolean(&P::recurrent_without_replay, "replay.recurrent_without_replay", true,
              "recurrent input (lambda = 1) during the reward period also when replay is off (published)"),
      real(&P::replay_disruption, "replay.disruption", 0.0, "", 0, 1, false,
           "probability that a goal visit's replay is disrupted: the injection does not happen, the reward period is otherwise unchanged (one uniform per visit from its own stream; docs/model.md, replay disruption)"),
      trials(&P::disruption_first, &P::disruption_last, "replay.disruption_trials",
             "the trials replay.disruption applies to: all, N, N-M, N- or -M (1-based, inclusive)"),
      real(&P::reward_duration, "reward.goal_duration", 2.0, "s", 0, 1e3, true, "R = +1 period at the goal; psi and eligibility reset at its end"),
      real(&P::wall_reward_duration, "reward.wall_duration", 0.5, "s", 0, 1e3, false, "R = -1 period at a wall"),
      choice(&P::trial_reset, "trial.reset", TrialReset::psi_elig, {"psi_elig", "all"},
             "between trials reset only psi and eligibility (published) or all variables but the weights (paper)"),
      choice(&P::wall_network, "wall.network", WallNetwork::frozen, {"frozen", "running"},
             "during a wall manoeuvre: network frozen apart from the R = -1 weight updates with e frozen, then e and psi reset (published), or all variables run with R = -1 (paper)"),
      // ---- task: docs/model.md §N1
      real(&P::arena_radius, "arena.radius", 1.0, "m", 0, 100, true, "radius of the circular arena (assumption: 1.0 m); the place-field grid scales with it and with place.grid_n (place.grid_spacing)"),
      real(&P::goal_x, "goal.x", 0.0, "m", -100, 100, false, "goal square centre x"),
      real(&P::goal_y, "goal.y", 0.7, "m", -100, 100, false, "goal square centre y"),
      real(&P::goal_half_width, "goal.half_width", 0.15, "m", 0, 100, true, "goal square half width"),
      choice(&P::task_kind, "task.kind", 0, task::names(), task::documentation()),
      real(&P::goal_moved_x, "goal.moved_x", -0.6, "m", -100, 100, false, "reversal task: goal square centre x after the move"),
      real(&P::goal_moved_y, "goal.moved_y", 0.3, "m", -100, 100, false, "reversal task: goal square centre y after the move"),
      integer(&P::goal_move_after, "goal.move_after_trial", 15, "", 0, 1000000,
              "reversal task: trials 1..N use goal.x, goal.y; trials after N the moved goal"),
      real(&P::start1_x, "start.first_x", -0.7, "m", -100, 100, false, "start x of trial 1"),
      real(&P::start1_y, "start.first_y", 0.0, "m", -100, 100, false, "start y of trial 1"),
      real(&P::start1_theta, "start.first_theta", 0.0, "rad", 0, two_pi, false, "start heading of trial 1"),
      real(&P::start_x_half, "start.x_half", 0.7, "m", 0, 100, false, "later starts: x ~ U[-x_half, x_half)"),
      real(&P::start_y_min, "start.y_min", -0.7, "m", -100, 100, false, "later starts: y ~ U(y_min, y_max]"),
      real(&P::start_y_max, "start.y_max", 0.0, "m", -100, 100, false, "later starts: upper bound of y"),
      real(&P::speed, "robot.speed", 0.2, "m/s", 0, 10, true, "forward speed while exploring"),
      real(&P::heading_gain, "robot.heading_gain", 1.0, "1/s", 0, 1e3, true, "heading controller omega = gain * wrap(theta_target - theta)"),
      real(&P::decision_interval, "decision.interval", 0.5, "s", 0, 1e3, true, "time between target-heading decisions"),
      real(&P::magnitude_threshold, "decision.magnitude_threshold", 1.0, "", 0, 1e3, false, "follow the action cells when |population vector of y~| >= this, else random walk"),
      real(&P::walk_noise, "walk.noise", 1.0, "rad", 0, std::numbers::pi, false, "random walk: target = heading + U(-noise, noise) (paper: 50 deg = 0.8727 rad)"),
      real(&P::walk_min_gap, "walk.min_gap", 2.0, "s", 0, 1e3, false, "random walk changes at most this often (paper: 0, every decision)"),
      real(&P::sonar_threshold, "wall.sonar_threshold", 0.03, "m", 0, 10, false, "a wall is detected when the nose sonar reads below this"),
      real(&P::backup_speed, "wall.backup_speed", 0.1, "m/s", 0, 10, false, "backing-up speed after a wall"),
      real(&P::backup_time, "wall.backup_time", 1.0, "s", 0, 100, false, "backing-up duration"),
      real(&P::wall_turn_rate, "wall.turn_rate", 2.0, "rad/s", 0, 100, false, "anticlockwise turn rate after backing up"),
      real(&P::wall_turn_until, "wall.turn_until", 2.5, "s", 0, 100, false, "the turn ends this long after the detection"),
      real(&P::timeout, "trial.timeout", 120.0, "s", 0, 1e6, true, "a trial ends unsuccessfully after this much exploration time"),
      real(&P::robot_time_per_iteration, "protocol.robot_time_per_iteration", 0.01, "s", 0, 1, true,
           "reference protocol: robot seconds per 10 ms network iteration (published clock: see docs/model.md §N8.8)"),
      choice(&P::decision_clock, "protocol.decision_clock", DecisionClock::iterations, {"iterations", "robot"},
             "reference protocol: decisions every decision.interval of network-iteration time (published) or of robot time (differs when robot_time_per_iteration != numerics.dt)"),
      choice(&P::reward_motion, "protocol.reward_motion", RewardMotion::stopped, {"stopped", "driving"},
             "reference protocol: during the reward period the robot stands at the goal (published) or keeps driving towards its target heading (a sensitivity test; the published update order reads no pose in the reward period, so the network is unchanged)"),
      // ---- MiRo-e body (manufacturer's specification)
      real(&P::body_mass, "body.mass", 3.3, "kg", 0, 1e3, true, "chassis mass"),
      real(&P::wheel_track, "body.wheel_track", 0.164, "m", 0, 10, true, "distance between the driven wheels"),
      real(&P::wheel_diameter, "body.wheel_diameter", 0.09, "m", 0, 10, true, "driven wheel diameter"),
      real(&P::max_wheel_speed, "body.max_wheel_speed", 0.4, "m/s", 0, 100, true, "maximum wheel rim speed"),
      real(&P::sonar_offset, "body.sonar_offset", 0.15, "m", 0, 10, false, "nose sonar ahead of the wheel axle (assumption)"),
      real(&P::sonar_max, "body.sonar_max", 1.0, "m", 0, 100, true, "sonar maximum range"),
      real(&P::physics_dt, "body.physics_dt", 0.01, "s", 0, 1, true, "rigid-body physics step (ODE body; 10 ms chosen by measurement, docs/body.md)"),
      choice(&P::body_model, "body.model", 0, body::registry().names(), body::documentation()),
      choice(&P::wall_contact, "body.wall_contact", WallContact::disc, {"disc", "box"},
             "ODE body: the geometry that touches the arena wall, the footprint disc (default) or the 0.40 x 0.16 m chassis box (a sensitivity test; docs/body.md)"),
      // ---- numerics
      choice(&P::integrator, "numerics.integrator", 0, integrate::registry().names(), integrate::documentation()),
      choice(&P::euler_scheme, "numerics.euler_scheme", EulerScheme::published, {"published", "plain"},
             "Euler: the published stepper (docs/model.md §N3) or plain explicit Euler on the right-hand side"),
      choice(&P::method, "numerics.method", integrate::Method::adams, {"adams", "bdf"},
             "CVODE method: Adams + fixed-point iteration, or BDF + matrix-free SPGMR"),
      choice(&P::precond, "numerics.precond", integrate::Precond::none, {"none", "jacobi"}, "BDF/SPGMR preconditioner"),
      real(&P::dt, "numerics.dt", 0.01, "s", 0, 1, true, "Euler step"),
      real(&P::rtol, "numerics.rtol", 1e-6, "", 0, 1, true, "CVODE relative tolerance"),
      real(&P::atol, "numerics.atol", 1e-8, "", 0, 1, true, "CVODE absolute tolerance (all components)"),
      real(&P::max_step, "numerics.max_step", 0.0, "s", 0, 1e3, false, "CVODE maximum step (0: unlimited)"),
      integer(&P::max_steps, "numerics.max_steps", 1000000, "", 1, 1000000000, "CVODE steps allowed between two outputs"),
      integer(&P::max_order, "numerics.max_order", 0, "", 0, 12, "CVODE maximum order (0: the method's own, 12 Adams / 5 BDF)"),
  };
}

std::string num(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);  // shortest round-trip text
  return std::string(buf, r.ptr);
}

// Kind::trials' text: "all", "N", "N-M", "N-", "-M" (white space around the dash allowed).
double parse_trials(const std::string& text, const std::string& prefix) {
  const std::string allowed = "; write all, N, N-M, N- or -M (trials 1.." + std::to_string(kMaxTrial) + ", inclusive)";
  if (text == "all") return trial_code(1, 0);
  auto number = [&](std::string t, long& out) {  // empty: false; else a whole number or throw
    while (!t.empty() && (t.back() == ' ' || t.back() == '\t')) t.pop_back();
    std::size_t b = 0;
    while (b < t.size() && (t[b] == ' ' || t[b] == '\t')) ++b;
    t = t.substr(b);
    if (t.empty()) return false;
    const auto r = std::from_chars(t.data(), t.data() + t.size(), out);
    if (r.ec != std::errc() || r.ptr != t.data() + t.size()) throw InputError(prefix + allowed);
    if (out < 1) throw InputError(prefix + " (trials are numbered from 1)" + allowed);
    if (out > kMaxTrial) throw InputError(prefix + " (at most trial " + std::to_string(kMaxTrial) + ")" + allowed);
    return true;
  };
  long first = 1, last = 0;
  const auto dash = text.find('-');
  if (dash == std::string::npos) {
    if (!number(text, first)) throw InputError(prefix + " (empty)" + allowed);
    last = first;
  } else {
    const bool has_first = number(text.substr(0, dash), first);
    const bool has_last = number(text.substr(dash + 1), last);
    if (!has_first && !has_last) throw InputError(prefix + allowed);
    if (!has_first) first = 1;
    if (!has_last) last = 0;
    if (has_last && last < first)
      throw InputError(prefix + " (its last trial is before its first)" + allowed);
  }
  return trial_code(first, last);
}

}  // namespace

const std::vector<ParamSpec>& param_table() {
  static const std::vector<ParamSpec> table = build_table();
  return table;
}

const ParamSpec* find_param(const std::string& key) {
  for (const auto& s : param_table())
    if (s.key == key) return &s;
  return nullptr;
}

Params default_params() {
  Params p{};
  for (const auto& s : param_table()) s.set(p, s.def);
  return p;
}

std::string format_value(const ParamSpec& spec, const Params& p) {
  const double v = spec.get(p);
  switch (spec.kind) {
    case Kind::boolean:
    case Kind::choice:
      return spec.choices[std::size_t(v)];
    case Kind::integer:
      return std::to_string(int(v));
    case Kind::trials: {
      const auto [first, last] = trial_range(v);
      if (first == 1 && last == 0) return "all";
      if (first == last) return std::to_string(first);
      return std::to_string(first) + "-" + (last == 0 ? "" : std::to_string(last));
    }
    case Kind::real:
      break;
  }
  return num(v);
}

std::string allowed_text(const ParamSpec& spec) {
  if (spec.kind == Kind::trials) return "all, N, N-M, N- or -M (trials 1.." + std::to_string(kMaxTrial) + ", inclusive)";
  if (spec.kind == Kind::boolean || spec.kind == Kind::choice) {
    std::string out;
    for (const auto& c : spec.choices) out += (out.empty() ? "" : "|") + c;
    return out;
  }
  auto bound = [](double b) { return b >= kInf ? std::string("inf") : num(b); };
  std::string out(spec.lo_open ? "(" : "[");
  out += bound(spec.lo);
  out += ", ";
  out += bound(spec.hi);
  out += ']';
  return out;
}

double parse_value(const ParamSpec& spec, const std::string& raw, const std::string& where) {
  // ASCII white space only: std::isspace follows the locale (a Latin-1 locale counts 0xA0).
  const auto space = [](char c) { return c == ' ' || c == '\t' || c == '\n' || c == '\v' || c == '\f' || c == '\r'; };
  std::string text = raw;
  while (!text.empty() && space(text.back())) text.pop_back();
  std::size_t b = 0;
  while (b < text.size() && space(text[b])) ++b;
  text = text.substr(b);
  const std::string prefix = (where.empty() ? "" : where + ": ") + "key '" + spec.key + "' value '" + shown(text) + "'";
  if (spec.kind == Kind::boolean || spec.kind == Kind::choice) {
    for (std::size_t i = 0; i < spec.choices.size(); ++i)
      if (spec.choices[i] == text) return double(i);
    if (spec.kind == Kind::boolean) {
      if (text == "on" || text == "1" || text == "yes") return 1.0;
      if (text == "off" || text == "0" || text == "no") return 0.0;
    }
    throw InputError(prefix + " is not one of " + allowed_text(spec));
  }
  if (spec.kind == Kind::trials) return parse_trials(text, prefix + " is not a range of trials");
  if (text.empty()) throw InputError(prefix + " is empty; allowed range " + allowed_text(spec));
  double v = 0;  // strtod's syntax without its locale (a decimal comma would misread every preset)
  if (!parse_real(text, v) || !std::isfinite(v))
    throw InputError(prefix + " is not a finite number; allowed range " + allowed_text(spec));
  if (spec.kind == Kind::integer && v != std::floor(v))
    throw InputError(prefix + " is not a whole number; allowed range " + allowed_text(spec));
  const bool below = spec.lo_open ? !(v > spec.lo) : !(v >= spec.lo);
  if (below || v > spec.hi)
    throw InputError(prefix + " is out of range; allowed range " + allowed_text(spec));
  return v;
}

bool published_loop(const Params& p) {
  return integrate::registry().at(p.integrator).published_scheme() && p.euler_scheme == EulerScheme::published;
}

double geometry_scale(const Params& p) { return (p.arena_radius / 1.0) * (double(kDefaultGrid) / p.grid_n); }
double effective_spacing(const Params& p) { return p.grid_spacing * geometry_scale(p); }
double effective_field_width(const Params& p) { return p.field_width * geometry_scale(p); }

void validate(const Params& p) {
  auto fail = [](const std::string& m) { throw InputError("inconsistent parameters: " + m); };
  if (const long syn = long(p.grid_n) * p.grid_n * p.action_count; syn > kMaxSynapses)
    fail("place.grid_n = " + std::to_string(p.grid_n) + " and action.count = " + std::to_string(p.action_count) +
         " give " + std::to_string(syn) +
         " synapses (place.grid_n^2 x action.count), more than the " + std::to_string(kMaxSynapses) +
         " supported (the CVODE state holds two values per synapse)");
  if (p.psi_max < p.psi_ss) fail("psi.max (" + num(p.psi_max) + ") must be >= psi.ss (" + num(p.psi_ss) + ")");
  if (p.start_y_max < p.start_y_min) fail("start.y_max must be >= start.y_min");
  if (p.speed > p.max_wheel_speed) fail("robot.speed exceeds body.max_wheel_speed");
  replay::mechanism(p).validate(p);
  if (p.wall_turn_until < p.backup_time) fail("wall.turn_until must be >= wall.backup_time");
  const bool published = published_loop(p);
  // The published stepper has neither of these (they would be silently ignored).
  if (published && p.wall_network == WallNetwork::running)
    fail("wall.network = running needs the continuous model (numerics.integrator = cvode, or euler with numerics.euler_scheme = plain): the published loop has only the frozen wall procedure");
  if (published && p.inhibition)
    fail("inhibition.enabled = true needs the continuous model (numerics.integrator = cvode, or euler with numerics.euler_scheme = plain): the published stepper has no global inhibition");
  if (!published && p.decision_clock != DecisionClock::iterations)
    fail("protocol.decision_clock = robot applies to the published loop only (numerics.integrator = euler, numerics.euler_scheme = published); the continuous protocol has one clock");
  if (!published && p.reward_motion != RewardMotion::stopped)
    fail("protocol.reward_motion = driving applies to the published loop only (numerics.integrator = euler, numerics.euler_scheme = published)");
  // The fixed step against the protocol's clock: every decision and reward period gets a step,
  // and a trial's time-out is a countable number of steps (1e-300 s would be 1e302 of them).
  if (integrate::registry().at(p.integrator).fixed_step()) {
    if (p.dt > p.decision_interval)
      fail("numerics.dt (" + num(p.dt) + " s) exceeds decision.interval (" + num(p.decision_interval) +
           " s): the Euler loop would decide less often than asked");
    if (p.dt > p.reward_duration)
      fail("numerics.dt (" + num(p.dt) + " s) exceeds reward.goal_duration (" + num(p.reward_duration) + " s)");
    const double steps = p.timeout / p.dt;
    if (!(steps <= kMaxStepsPerTrial))
      fail("numerics.dt = " + num(p.dt) + " s gives " + num(steps) + " steps per trial time-out (trial.timeout = " +
           num(p.timeout) + " s), more than " + num(kMaxStepsPerTrial) + "; use numerics.dt >= " +
           num(p.timeout / kMaxStepsPerTrial));
    if (published && p.decision_clock == DecisionClock::robot && !(p.decision_interval / p.robot_time_per_iteration <= kMaxStepsPerTrial))
      fail("decision.interval / protocol.robot_time_per_iteration is more than " + num(kMaxStepsPerTrial) + " iterations");
  }
  if (!body::registry().at(p.body_model).box_contact() && p.wall_contact != WallContact::disc)
    fail("body.wall_contact = box needs body.model = ode (the " + body::registry().names()[std::size_t(p.body_model)] +
         " body's footprint is a disc)");
  task::kind(p).validate(p);
}

std::string parameters_markdown() {
  std::ostringstream os;
  os << "| key | default (reference) | unit | allowed | meaning |\n|---|---|---|---|---|\n";
  const Params d = default_params();
  // A '|' inside a cell (choice lists, |population vector|) would split the row: escaped.
  auto cell = [](std::string v) {
    for (std::size_t i = v.find('|'); i != std::string::npos; i = v.find('|', i + 2)) v.replace(i, 1, "\\|");
    return v;
  };
  for (const auto& s : param_table())
    os << "| `" << s.key << "` | " << cell(format_value(s, d)) << " | " << s.unit << " | " << cell(allowed_text(s))
       << " | " << cell(s.doc) << " |\n";
  return os.str();
}

}  // namespace revreplay::model
