#include "io/h5_describe.hpp"

#include "io/csv.hpp"
#include "model/network.hpp"

namespace revreplay::io {
namespace {

// The orders' texts for this network's size ("row * 10", "i * 5 degrees" by default).
std::string cell_order(const model::Params& p) {
  return "cell = row * " + std::to_string(p.grid_n) + " + col; row 0 is the north (largest y), col 0 the west (smallest x)";
}
std::string action_order(const model::Params& p) {
  std::string step;
  append_number(step, 360.0 / p.action_count);
  return "action cell i prefers the heading i * " + step + " degrees (0 = east, anticlockwise)";
}

std::vector<std::string> numbered(const std::string& prefix, int n) {
  std::vector<std::string> v;
  for (int i = 0; i < n; ++i) v.push_back(prefix + std::to_string(i));
  return v;
}

// "description", "columns" (if any) and "units": one unit per column (or one for a 1-D dataset).
void describe(H5File& f, const std::string& name, const std::string& description, const std::vector<std::string>& columns,
              const std::string& unit) {
  f.attr(name, "description", description);
  if (!columns.empty()) f.attr_strings(name, "columns", columns);
  f.attr_strings(name, "units", std::vector<std::string>(columns.empty() ? 1 : columns.size(), unit));
}

// The place-cell series of trace.h5: [T, 100], column j = cell j.
struct Series {
  const char* name;
  const char* prefix;  // of the CSV's columns
  const char* unit;
  const char* description;
};
constexpr Series kPlaceSeries[] = {
    {"rates", "rate_", "Hz", "place-cell rates x at the sample times"},
    {"currents", "I_", "A", "place-cell currents I"},
    {"psi", "psi_", "", "intrinsic plasticity psi"},
    {"stp_d", "D_", "", "short-term depression D"},
    {"stp_f", "F_", "", "short-term facilitation F"},
    {"place_input", "I_place_", "A", "place input I_place (in a reward period the last exploration value, what reverse replay injects)"},
};
constexpr Series kActionSeries[] = {
    {"action_mean", "ytilde_", "", "noise-free action means y~"},
    {"action", "y_", "", "the y of the eligibility (in a reward period y - y~ is the replay target)"},
};

// The event names a file of configuration p can hold, each with its meaning. replay_disrupted is
// listed only where replay.disruption > 0 (it cannot occur otherwise), so a file of the default
// configuration describes itself exactly as v0.4.0's did.
std::vector<std::string> trace_event_codes(const model::Params& p) {
  std::vector<std::string> c = {
      "reward_on: a reward period begins (the first row of a run of +1 rows)",
      "replay_injection_start: the first injection of the replay mechanism", "replay_injection_end: the last one ends",
      "reset: psi and e reset (the reward period ends)", "wall: a wall hit (the first row of a run of -1 rows)",
      "wall_reset: psi and e reset after the wall's frozen updates", "wall_end: the wall procedure ends"};
  if (p.replay_disruption > 0)
    c.push_back("replay_disrupted: this goal visit's replay is blocked (replay.disruption; at the reward onset)");
  return c;
}

void describe_matrix(H5File& f, const model::Params& p, const std::string& name, const std::string& what) {
  describe(f, name, what + " (row i = action cell, column j = place cell)", numbered("place_", model::place_count(p)), "");
  f.attr_strings(name, "rows", numbered("action_", p.action_count));
  f.attr(name, "row_order", action_order(p));
  f.attr(name, "cell_order", cell_order(p));
}

}  // namespace

void describe_trace_h5(H5File& f, const model::Params& p, const std::vector<std::string>& snapshot_tokens) {
  const model::Network net(p);
  const int kPlace = net.n_place(), kAction = net.n_action();
  const std::string kCellOrder = cell_order(p), kActionOrder = action_order(p);
  std::vector<double> x, y;
  for (int j = 0; j < kPlace; ++j) x.push_back(net.centre_x(j)), y.push_back(net.centre_y(j));
  f.attr_doubles("/", "cell_x", x);  // m: the field centre of place cell j
  f.attr_doubles("/", "cell_y", y);
  f.attr("/", "cell_order", kCellOrder);
  describe(f, "t", "sample times (the t column of every per-sample CSV)", {}, "s");
  for (const Series& s : kPlaceSeries) {
    describe(f, s.name, s.description, numbered(s.prefix, kPlace), s.unit);
    f.attr(s.name, "cell_order", kCellOrder);
  }
  for (const Series& s : kActionSeries) {
    describe(f, s.name, s.description, numbered(s.prefix, kAction), s.unit);
    f.attr(s.name, "row_order", kActionOrder);
  }
  describe_matrix(f, p, "weights_final", "weights W at the end");
  describe_matrix(f, p, "elig_final", "eligibility e at the end");
  for (const std::string& tok : snapshot_tokens) {
    describe_matrix(f, p, "weights_t" + tok, "weights W at the last sample <= " + tok + " s");
    describe_matrix(f, p, "elig_t" + tok, "eligibility e at the last sample <= " + tok + " s");
  }
  describe(f, "events/t", "event times", {}, "s");
  describe(f, "events/name", "event names", {}, "");
  f.attr_strings("events/name", "codes", trace_event_codes(p));
  f.attr_int("/", "n_place", kPlace);
  f.attr_int("/", "n_action", kAction);
}

void describe_activity_h5(H5File& f, const model::Params& p) {
  const int kPlace = model::place_count(p), kAction = p.action_count;
  const std::string kCellOrder = cell_order(p);
  describe(f, "t", "experiment clock of each row (robot seconds, continuing across trials)", {}, "s");
  describe(f, "trial", "trial of each row (1 = the first)", {}, "");
  describe(f, "pose", "the robot's pose", {"x", "y", "theta"}, "");
  f.attr_strings("pose", "units", {"m", "m", "rad"});
  describe(f, "reward", "the phase of each row", {}, "");
  f.attr_strings("reward", "codes", {"-1: wall manoeuvre", "0: exploring", "1: reward period at the goal"});
  describe(f, "action", "population vector of the noise-free action means y~", {"angle", "magnitude"}, "");
  f.attr_strings("action", "units", {"rad", ""});
  describe(f, "rates", "place-cell rates (column j = cell j, the CSV's r<j>)", numbered("r", kPlace), "Hz");
  f.attr("rates", "cell_order", kCellOrder);
  describe(f, "cells", "place-field centres: row j is place cell j", {"x", "y"}, "m");
  f.attr("cells", "cell_order", kCellOrder);
  describe(f, "events/trial", "trial of each event", {}, "");
  describe(f, "events/t", "event times (experiment clock)", {}, "s");
  describe(f, "events/name", "event names", {}, "");
  std::vector<std::string> codes = {"goal: the robot enters the goal square", "timeout: the trial's time-out",
                                    "stuck_at_wall: the trial is given up at the wall", "pinned: a pinned episode begins",
                                    "goal_moved: the first trial whose goal differs from trial 1's"};
  for (const std::string& c : trace_event_codes(p)) codes.push_back(c);
  f.attr_strings("events/name", "codes", codes);
  f.attr_int("/", "n_place", kPlace);
  f.attr_int("/", "n_action", kAction);
}

}  // namespace revreplay::io
