#include "experiment/trials.hpp"

#include <charconv>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include "common/errors.hpp"
#include "io/csv.hpp"
#include "io/integrity.hpp"

namespace revreplay::experiment {
namespace fs = std::filesystem;

namespace {

using R = sim::TrialRecord;

const std::vector<TrialColumn> kColumns = {
    {"experiment", ColumnKind::integer, [](const R& r) { return double(r.experiment); }, [](R& r, double v) { r.experiment = int(v); }},
    {"trial", ColumnKind::integer, [](const R& r) { return double(r.trial); }, [](R& r, double v) { r.trial = int(v); }},
    {"time_to_goal_s", ColumnKind::real, [](const R& r) { return r.time_to_goal; }, [](R& r, double v) { r.time_to_goal = v; }},
    {"timed_out", ColumnKind::flag, [](const R& r) { return r.timed_out ? 1.0 : 0.0; }, [](R& r, double v) { r.timed_out = v != 0; }},
    {"wall_hits", ColumnKind::integer, [](const R& r) { return double(r.wall_hits); }, [](R& r, double v) { r.wall_hits = int(v); }},
    {"random_walk_fraction", ColumnKind::real, [](const R& r) { return r.random_walk_fraction; },
     [](R& r, double v) { r.random_walk_fraction = v; }},
    {"mean_action_magnitude", ColumnKind::real, [](const R& r) { return r.mean_action_magnitude; },
     [](R& r, double v) { r.mean_action_magnitude = v; }},
    {"replays", ColumnKind::integer, [](const R& r) { return double(r.replays); }, [](R& r, double v) { r.replays = int(v); }},
    {"robot_time_s", ColumnKind::real, [](const R& r) { return r.robot_time; }, [](R& r, double v) { r.robot_time = v; }},
    {"pinned_s", ColumnKind::real, [](const R& r) { return r.pinned_s; }, [](R& r, double v) { r.pinned_s = v; }},
    {"goal_x", ColumnKind::real, [](const R& r) { return r.goal_x; }, [](R& r, double v) { r.goal_x = v; }},
    {"goal_y", ColumnKind::real, [](const R& r) { return r.goal_y; }, [](R& r, double v) { r.goal_y = v; }},
    // (appended: readers of the leading columns, e.g. scripts/compare_outputs.sh, are unchanged)
    {"replays_disrupted", ColumnKind::integer, [](const R& r) { return double(r.replays_disrupted); },
     [](R& r, double v) { r.replays_disrupted = int(v); }},
};

// Field k of a part's row, as a number or an integer; InputError naming file, line, column.
struct RowReader {
  const std::string& path;
  int line;
  const std::vector<std::string>& v;
  std::string at(std::size_t k) const {
    return path + ":" + std::to_string(line) + ":" + std::to_string(k + 1) + " (" + kColumns[k].name + ")";
  }
  double real(std::size_t k) const {
    double x = 0;
    const std::string& t = v[k];
    const auto [p, ec] = std::from_chars(t.data(), t.data() + t.size(), x);
    if (t.empty() || ec != std::errc() || p != t.data() + t.size() || !std::isfinite(x))
      throw InputError(at(k) + ": value '" + io::shown(t) + "' is not a finite number");
    return x;
  }
  int whole(std::size_t k) const {
    const double x = real(k);
    if (x != std::floor(x) || std::fabs(x) > 2e9) throw InputError(at(k) + ": value '" + io::shown(v[k]) + "' is not a whole number");
    return int(x);
  }
  double value(std::size_t k) const {
    switch (kColumns[k].kind) {
      case ColumnKind::real:
        return real(k);
      case ColumnKind::flag: {
        const int b = whole(k);
        if (b != 0 && b != 1) throw InputError(at(k) + ": value '" + io::shown(v[k]) + "' is not 0 or 1");
        return b;
      }
      case ColumnKind::integer:
        break;
    }
    return whole(k);
  }
};

// Relative slack for the time checks on a part's rows (the times are computed, not counted).
constexpr double kTimeTolerance = 1e-9;

std::size_t column(const char* name) {
  for (std::size_t k = 0; k < kColumns.size(); ++k)
    if (std::string(kColumns[k].name) == name) return k;
  throw std::logic_error(std::string("no trials column ") + name);
}

std::string num(double v) {
  std::string s;
  io::append_number(s, v);
  return s;
}

// The ranges every trial row has: a row that passes the syntax can still be impossible.
void check_ranges(const RowReader& r, const sim::TrialRecord& t, double timeout) {
  auto range = [&](const char* name, bool ok, const std::string& what) {
    const std::size_t k = column(name);
    if (!ok) throw InputError(r.at(k) + ": value '" + io::shown(r.v[k]) + "' " + what);
  };
  range("time_to_goal_s", t.time_to_goal >= 0 && t.time_to_goal <= timeout * (1 + kTimeTolerance),
        "is not a time to goal in [0, trial.timeout = " + num(timeout) + "] s");
  range("time_to_goal_s", !t.timed_out || !std::isfinite(timeout) || std::fabs(t.time_to_goal - timeout) <= kTimeTolerance * timeout,
        "is not the time-out of a timed-out trial (" + num(timeout) + " s)");
  range("wall_hits", t.wall_hits >= 0, "is not a count (>= 0)");
  range("random_walk_fraction", t.random_walk_fraction >= 0 && t.random_walk_fraction <= 1, "is not a fraction in [0, 1]");
  range("mean_action_magnitude", t.mean_action_magnitude >= 0, "is not a magnitude (>= 0)");
  range("replays", t.replays >= 0, "is not a count (>= 0)");
  range("replays_disrupted", t.replays_disrupted >= 0, "is not a count (>= 0)");
  range("robot_time_s", t.robot_time >= 0, "is not a time (>= 0)");
  range("pinned_s", t.pinned_s >= 0, "is not a time (>= 0)");
}

std::vector<std::string> split_csv(const std::string& line) {
  std::vector<std::string> v;
  std::string tok;
  std::stringstream ss(line);
  while (std::getline(ss, tok, ',')) v.push_back(tok);
  if (!line.empty() && line.back() == ',') v.emplace_back();
  return v;
}

}  // namespace

const std::vector<TrialColumn>& trial_columns() { return kColumns; }

std::string trials_header() {
  std::string h;
  for (const TrialColumn& c : kColumns) {
    if (!h.empty()) h += ',';
    h += c.name;
  }
  return h;
}

std::string trial_line(const sim::TrialRecord& r) {
  std::string line;
  for (const TrialColumn& c : kColumns) {
    if (!line.empty()) line += ',';
    const double v = c.get(r);
    if (c.kind == ColumnKind::real) io::append_number(line, v);
    else line += std::to_string(static_cast<long long>(v));
  }
  return line;
}

std::string part_provenance_line(const std::string& digest) { return "# revreplay part config_sha256=" + digest; }

// Parses a part file back into trial records (resume, assemble, merge), checking everything.
bool read_part(const std::string& path, int experiment, int trials, const std::string& digest,
               std::vector<sim::TrialRecord>& out, double timeout) {
  std::error_code ec;
  const fs::file_status st = fs::symlink_status(path, ec);
  if (ec || !fs::exists(st)) return false;
  // A pipe would block the read forever, a link could point anywhere: parts are plain files.
  if (!fs::is_regular_file(st))
    throw InputError("part '" + path + "' is not a regular file (a link, a pipe or a device): not written by revreplay");
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError("part '" + path + "' cannot be opened");
  std::stringstream ss;
  ss << f.rdbuf();
  parse_part(ss.str(), path, experiment, trials, digest, out, timeout);
  return true;
}

void parse_part(const std::string& text, const std::string& path, int experiment, int trials, const std::string& digest,
                std::vector<sim::TrialRecord>& out, double timeout) {
  if (text.find('\r') != std::string::npos)
    throw InputError(path + ": has Windows (CRLF) line ends: the file was changed after revreplay wrote it (an editor, a "
                     "file transfer or git's autocrlf); nothing was changed");
  std::istringstream f(text);
  std::string line;
  int n = 1;
  if (!std::getline(f, line) || line.rfind("# revreplay part config_sha256=", 0) != 0)
    throw InputError(path + ":1: not a revreplay part file (no provenance line '# revreplay part config_sha256=...'; "
                     "written by an older revreplay?)");
  const std::string found = line.substr(line.find('=') + 1);
  if (found != digest)
    throw InputError(path + ": made by another configuration (config sha256 " + io::shown(found, 16) + " there, " +
                     digest.substr(0, 16) + "... now); nothing was changed");
  ++n;
  const std::string header = trials_header();
  if (!std::getline(f, line) || line != header)
    throw InputError(path + ":2: header '" + io::shown(line) + "' is not the trials header '" + header + "'");
  out.clear();
  while (std::getline(f, line)) {
    ++n;
    if (line.empty()) continue;
    const std::vector<std::string> v = split_csv(line);
    if (v.size() != kColumns.size())
      throw InputError(path + ":" + std::to_string(n) + ": " + std::to_string(v.size()) + " fields, expected " +
                       std::to_string(kColumns.size()) + " (line '" + io::shown(line) + "')");
    const RowReader r{path, n, v};
    sim::TrialRecord t;
    for (std::size_t k = 0; k < kColumns.size(); ++k) kColumns[k].set(t, r.value(k));
    check_ranges(r, t, timeout);
    if (t.experiment != experiment)
      throw InputError(r.at(0) + ": experiment " + std::to_string(t.experiment) + " in the part of experiment " +
                       std::to_string(experiment));
    if (t.trial != int(out.size()) + 1)
      throw InputError(r.at(1) + ": trial " + std::to_string(t.trial) + " where trial " + std::to_string(out.size() + 1) +
                       " was expected (a duplicated or missing row)");
    if (int(out.size()) >= trials)
      throw InputError(r.at(1) + ": more than the " + std::to_string(trials) + " trials of the configuration");
    out.push_back(t);
  }
  if (int(out.size()) != trials)
    throw InputError(path + ": " + std::to_string(out.size()) + " trials, expected " + std::to_string(trials) +
                     " (a truncated or foreign part)");
}

}  // namespace revreplay::experiment
