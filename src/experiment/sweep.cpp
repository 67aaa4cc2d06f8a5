#include "experiment/sweep.hpp"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <limits>
#include <map>
#include <set>
#include <sstream>

#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "common/number.hpp"
#include "experiment/arguments.hpp"
#include "experiment/runner.hpp"
#include "io/config.hpp"
#include "io/csv.hpp"
#include "io/integrity.hpp"
#include "io/manifest.hpp"
#include "sim/preflight.hpp"

namespace revreplay::experiment {
namespace fs = std::filesystem;

namespace {

// A comma-separated list, entries trimmed; an empty entry (a trailing or doubled comma) is an
// error naming `where`, not silently dropped.
std::vector<std::string> split_list(const std::string& v, const std::string& where) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : v + ",") {
    if (c == ',') {
      out.push_back(io::trim_copy(cur));
      cur.clear();
    } else {
      cur += c;
    }
  }
  for (std::size_t i = 0; i < out.size(); ++i)
    if (out[i].empty())
      throw InputError(where + ": entry " + std::to_string(i + 1) + " of '" + io::shown(v) +
                       "' is empty (a trailing or doubled comma?)");
  return out;
}

// One path component from a condition's name: no '/', '\\' or control characters (each becomes
// '_'), not hidden, not '.' or '..', at most 255 bytes; so every condition directory is a child
// of --out and nothing else.
std::string path_component(const std::string& name, const std::string& where) {
  std::string out;
  for (char c : name) {
    const unsigned char u = static_cast<unsigned char>(c);
    out += (c == '/' || c == '\\' || u < 0x20 || u == 0x7F) ? '_' : c;
  }
  if (!out.empty() && out[0] == '.') out[0] = '_';
  if (out.empty()) throw InputError(where + ": a condition has an empty name");
  if (out.size() > 255)
    throw InputError(where + ": condition '" + io::shown(out) + "' makes a directory name of " + std::to_string(out.size()) +
                     " bytes (at most 255); name it with a [condition.NAME] section");
  return out;
}

// The name a preset gives its conditions: a built-in preset's name, a file's stem.
std::string preset_stem(const std::string& preset) {
  if (!io::embedded_preset(preset).empty()) return preset;
  return fs::path(preset).stem().string();
}

int to_int(const io::IniEntry& e, const std::string& where, long long lo, unsigned long long hi) {
  long long v = 0;
  if (!parse_integer(e.value, v) || v < lo || (v > 0 && static_cast<unsigned long long>(v) > hi))
    throw InputError(where + ":" + std::to_string(e.line) + ": key '" + e.key + "' value '" + io::shown(e.value) +
                     "' must be a whole number in [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
  return int(v);
}

std::string fmt(double v) {
  std::string s;
  io::append_number(s, v);
  return s;
}

}  // namespace

SweepConfig read_sweep(const std::string& path, const std::vector<std::string>& overrides) {
  return parse_sweep(io::read_file(path, "sweep config"), path, overrides);
}

namespace {

using Settings = std::vector<std::pair<std::string, std::string>>;

// A sweep file's sections, as read: [sweep] into the config, the rest kept with line numbers.
struct Sections {
  std::vector<std::string> presets = {"reference"};
  std::vector<io::IniEntry> sets, grid;
  std::map<std::string, std::vector<io::IniEntry>> conditions;
  std::vector<std::string> condition_order;
};

void read_sweep_key(const io::IniEntry& e, const std::string& path, SweepConfig& cfg, Sections& sec) {
  const std::string at = path + ":" + std::to_string(e.line);
  const std::string k = e.key.substr(6);
  if (k == "name") cfg.name = e.value;
  else if (k == "presets") {
    sec.presets = split_list(e.value, at + ": key 'sweep.presets'");
    for (std::size_t i = 0; i < sec.presets.size(); ++i)
      for (std::size_t j = 0; j < i; ++j)
        if (sec.presets[i] == sec.presets[j])
          throw InputError(at + ": key 'sweep.presets' lists '" + io::shown(sec.presets[i]) + "' twice");
  }
  else if (k == "experiments") cfg.experiments = to_int(e, path, kExperimentsRange.lo, kExperimentsRange.hi);
  else if (k == "trials") cfg.trials = to_int(e, path, kTrialsRange.lo, kTrialsRange.hi);
  else if (k == "seed") cfg.seed = std::uint64_t(to_int(e, path, 0, 2147483647));
  else if (k == "paired") {
    if (e.value != "true" && e.value != "false")
      throw InputError(at + ": key 'sweep.paired' value '" + io::shown(e.value) + "' is not one of true|false");
    cfg.paired = e.value == "true";
  } else {
    throw InputError(at + ": unknown key '" + io::shown(e.key) + "' (sweep: name, presets, experiments, trials, seed, paired)");
  }
}

Sections read_sections(const std::vector<io::IniEntry>& entries, const std::string& path, SweepConfig& cfg) {
  Sections sec;
  for (const io::IniEntry& e : entries) {
    const std::string at = path + ":" + std::to_string(e.line);
    if (e.key.rfind("sweep.", 0) == 0) {
      read_sweep_key(e, path, cfg, sec);
    } else if (e.key.rfind("set.", 0) == 0) {
      sec.sets.push_back({e.key.substr(4), e.value, e.line});
    } else if (e.key.rfind("grid.", 0) == 0) {
      sec.grid.push_back({e.key.substr(5), e.value, e.line});
    } else if (e.key.rfind("condition.", 0) == 0) {
      const std::string rest = e.key.substr(10);
      const auto dot = rest.find('.');
      if (dot == std::string::npos) throw InputError(at + ": malformed key '" + io::shown(e.key) + "'");
      const std::string name = rest.substr(0, dot);
      if (name.empty()) throw InputError(at + ": a [condition.NAME] section needs a name (got '" + io::shown(e.key) + "')");
      if (!sec.conditions.count(name)) sec.condition_order.push_back(name);
      sec.conditions[name].push_back({rest.substr(dot + 1), e.value, e.line});
    } else {
      throw InputError(at + ": unknown key '" + io::shown(e.key) + "' (sections: [sweep], [set], [grid], [condition.NAME])");
    }
  }
  if (sec.presets.empty()) throw InputError(path + ": sweep.presets is empty");
  return sec;
}

// A key set in two places would be silently overridden by one of them: refuse.
void refuse_double_settings(const Sections& sec, const std::string& path, const std::vector<std::string>& overrides) {
  for (const io::IniEntry& g : sec.grid) {
    for (const io::IniEntry& e : sec.sets)
      if (e.key == g.key)
        throw InputError(path + ":" + std::to_string(e.line) + ": key '" + e.key + "' is set in [set] and in [grid] (line " +
                         std::to_string(g.line) + ")");
    for (const auto& [name, es] : sec.conditions)
      for (const auto& e : es)
        if (e.key == g.key)
          throw InputError(path + ":" + std::to_string(e.line) + ": key '" + e.key + "' is set in [condition." + name +
                           "] and in [grid] (line " + std::to_string(g.line) + ")");
  }
  for (std::size_t i = 0; i < overrides.size(); ++i) {
    const std::string& o = overrides[i];
    const std::string key = io::trim_copy(o.substr(0, o.find('=')));
    for (std::size_t j = 0; j < i; ++j)
      if (io::trim_copy(overrides[j].substr(0, overrides[j].find('='))) == key)
        throw InputError("--set '" + io::shown(overrides[j]) + "' and --set '" + io::shown(o) + "' both set '" +
                         io::shown(key) + "'; give it once");
    for (const io::IniEntry& g : sec.grid)
      if (g.key == key)
        throw InputError("--set '" + io::shown(o) + "': " + path + ":" + std::to_string(g.line) + " sweeps '" + key +
                         "' in [grid]; a --set would be overridden by the grid");
    for (const auto& [name, es] : sec.conditions)
      for (const auto& e : es)
        if (e.key == key)
          throw InputError("--set '" + io::shown(o) + "': " + path + ":" + std::to_string(e.line) + " sets '" + key +
                           "' in [condition." + name + "]; a --set would be overridden by the condition");
  }
}

// A grid list that names one value twice (by meaning: 0.04 and 0.040, true and on) would run one
// condition twice under two names.
void refuse_repeated_values(const std::string& key, const std::vector<std::string>& values, const std::string& at) {
  const model::ParamSpec* spec = model::find_param(key);
  if (!spec) throw InputError(at + ": unknown key '" + io::shown(key) + "' (see `revreplay params`)");
  std::vector<double> seen;
  for (std::size_t i = 0; i < values.size(); ++i) {
    const double v = model::parse_value(*spec, values[i], at);
    for (std::size_t j = 0; j < seen.size(); ++j)
      if (seen[j] == v)
        throw InputError(at + ": grid key '" + key + "' lists one value twice ('" + io::shown(values[j]) + "', entry " +
                         std::to_string(j + 1) + ", and '" + io::shown(values[i]) + "', entry " + std::to_string(i + 1) + ")");
    seen.push_back(v);
  }
}

// The grid's cartesian product (first key varies slowest), then the explicit conditions; one
// unnamed "base" condition when there are neither.
void combinations(const Sections& sec, const std::string& path, std::vector<Settings>& combos, std::vector<std::string>& names) {
  double n = double(sec.presets.size());
  for (const io::IniEntry& g : sec.grid) n *= double(split_list(g.value, path + ":" + std::to_string(g.line)).size());
  if (n > 100000) throw InputError(path + ": the grid has " + std::to_string(long(n)) + " conditions (at most 100000)");
  if (!sec.grid.empty()) {
    combos = {{}};
    for (const io::IniEntry& g : sec.grid) {
      const std::string at = path + ":" + std::to_string(g.line);
      const std::vector<std::string> values = split_list(g.value, at + ": grid key '" + g.key + "'");
      refuse_repeated_values(g.key, values, at);
      std::vector<Settings> next;
      for (const auto& c : combos)
        for (const auto& v : values) {
          auto d = c;
          d.emplace_back(g.key, v);
          next.push_back(d);
        }
      combos = next;
    }
    for (const auto& c : combos) {
      std::string name;
      for (const auto& [k, v] : c) name += (name.empty() ? "" : "__") + k + "=" + v;
      names.push_back(name);
    }
  }
  for (const auto& name : sec.condition_order) {
    Settings c;
    for (const auto& e : sec.conditions.at(name)) c.emplace_back(e.key, e.value);
    combos.push_back(c);
    names.push_back(name);
  }
  if (combos.empty()) {
    combos = {{}};
    names = {"base"};
  }
}

// preset -> [set] -> --set -> the condition's own settings; validated, errors naming the condition.
model::Params condition_params(const Sections& sec, const std::string& path, const std::vector<std::string>& overrides,
                               const std::string& preset, const Settings& combo, const std::string& combo_name,
                               const std::string& cond_name, std::set<std::string>& preflighted) {
  io::ResolvedConfig rc = io::resolve(preset, {}, false);
  for (const auto& e : sec.sets) io::apply_override(rc.params, e.key + "=" + e.value, path + ":" + std::to_string(e.line));
  for (const auto& o : overrides) io::apply_override(rc.params, o, "--set '" + o + "'");
  for (const auto& [k, v] : combo) {
    int line = 0;  // of the grid or condition entry, for messages
    for (const auto& g : sec.grid)
      if (g.key == k) line = g.line;
    for (const auto& [n, es] : sec.conditions)
      for (const auto& e : es)
        if (e.key == k && n == combo_name) line = e.line;
    io::apply_override(rc.params, k + "=" + v, path + ":" + std::to_string(line));
  }
  try {
    model::validate(rc.params);
    if (preflighted.insert(sim::preflight_key(rc.params)).second) sim::preflight(rc.params);
  } catch (const InputError& e) {
    throw InputError(path + ": condition '" + cond_name + "': " + e.what());
  }
  return rc.params;
}

// Structural completeness last, so that a bad line is named first.
void require_counts(const std::vector<io::IniEntry>& entries, const std::string& path) {
  bool has_sweep = false, has_experiments = false, has_trials = false;
  for (const io::IniEntry& e : entries) {
    has_sweep = has_sweep || e.key.rfind("sweep.", 0) == 0;
    has_experiments = has_experiments || e.key == "sweep.experiments";
    has_trials = has_trials || e.key == "sweep.trials";
  }
  if (!has_sweep)
    throw InputError(path + ": no [sweep] section (an empty or foreign file?); a sweep file names at least "
                     "[sweep] experiments = N and trials = T");
  if (!has_experiments || !has_trials)
    throw InputError(path + ": [sweep] must give both experiments and trials (nothing is assumed)");
}

}  // namespace

SweepConfig parse_sweep(const std::string& text, const std::string& path, const std::vector<std::string>& overrides) {
  SweepConfig cfg;
  cfg.path = path;
  const std::vector<io::IniEntry> entries = io::parse_ini(text, path);
  const Sections sec = read_sections(entries, path, cfg);
  refuse_double_settings(sec, path, overrides);
  std::vector<Settings> combos;
  std::vector<std::string> combo_names;
  combinations(sec, path, combos, combo_names);
  std::set<std::string> names, preflighted;
  for (const std::string& preset : sec.presets) {
    for (std::size_t c = 0; c < combos.size(); ++c) {
      Condition cond;
      cond.preset = preset;
      cond.name = path_component(preset_stem(preset) + "__" + combo_names[c], path);
      if (!names.insert(cond.name).second) throw InputError(path + ": condition '" + cond.name + "' appears twice");
      cond.params = condition_params(sec, path, overrides, preset, combos[c], combo_names[c], cond.name, preflighted);
      cond.settings = combos[c];
      cfg.conditions.push_back(cond);
    }
  }
  require_counts(entries, path);
  return cfg;
}

Shard parse_shard(const std::string& text) {
  Shard s;
  const auto slash = text.find('/');
  long long k = 0, n = 0;
  const auto fits = [](long long v) { return v >= std::numeric_limits<int>::min() && v <= std::numeric_limits<int>::max(); };
  if (slash == std::string::npos || !parse_integer(std::string_view(text).substr(0, slash), k) ||
      !parse_integer(std::string_view(text).substr(slash + 1), n) || !fits(k) || !fits(n))
    throw InputError("--shard '" + text + "' must be K/N (e.g. 2/8)");
  s.k = int(k);
  s.n = int(n);
  if (s.n < 1 || s.k < 1 || s.k > s.n) throw InputError("--shard '" + text + "': need 1 <= K <= N");
  return s;
}

SweepOutcome run_sweep(const SweepConfig& cfg, const std::string& out, int threads, const Shard& shard, bool resume,
                       bool quiet, const std::atomic<bool>& stop) {
  const auto t0 = std::chrono::steady_clock::now();
  SweepOutcome o;
  std::vector<Item> items;
  const std::map<std::string, Provenance> provs = sweep_provenance(cfg);
  if (resume) check_provenance(out, provs, "--resume");
  std::map<std::string, std::vector<bool>> done_by_dir;
  for (std::size_t c = 0; c < cfg.conditions.size(); ++c) {
    const Condition& cond = cfg.conditions[c];
    for (int k = 0; k < cfg.experiments; ++k) {
      const long idx = long(c) * cfg.experiments + k;
      if (idx % shard.n != shard.k - 1) continue;
      ++o.items;
      const std::string dir = out + "/" + cond.name;
      std::vector<sim::TrialRecord> tmp;
      std::vector<bool>& done = done_by_dir[dir];
      done.resize(std::size_t(cfg.experiments), false);
      if (resume && read_part(part_path(dir, k), k, cfg.trials, provs.at(cond.name).digest, tmp, cond.params.timeout)) {
        ++o.done;
        ++o.resumed;
        done[std::size_t(k)] = true;
        continue;
      }
      Item it;
      it.params = &cond.params;
      it.dir = dir;
      it.spec.index = k;
      it.spec.seed = cfg.seed;
      it.spec.condition = std::uint64_t(c) + 1;
      it.spec.shared_condition = cfg.paired ? 0 : std::uint64_t(c) + 1;
      it.spec.trials = cfg.trials;
      it.digest = provs.at(cond.name).digest;
      items.push_back(it);
    }
  }
  // Everything on disk belongs to this sweep: from here on the directory is written.
  write_provenance(out, provs);
  for (const auto& [dir, done] : done_by_dir) remove_stale(dir, done);
  const ItemsOutcome io = run_items(items, threads, stop, quiet, "sweep: ");
  for (std::size_t i = 0; i < items.size(); ++i) o.done += io.done[i] ? 1 : 0;
  o.failed = int(io.failures.size());
  if (!io.failures.empty()) {
    std::string f = "condition,experiment,message\n";
    for (const Failure& e : io.failures) {
      const Item& it = items[std::size_t(e.experiment)];
      f += fs::path(it.dir).filename().string() + "," + std::to_string(it.spec.index) + "," + io::Json::quote(e.message) + "\n";
    }
    io::write_text(out + "/failures" + (shard.n > 1 ? "_shard" + std::to_string(shard.k) : std::string()) + ".csv", f);
  }
  o.interrupted = stop.load();  // a stop request at any moment is reported
  o.simulated_seconds = io.simulated_seconds;
  o.wall_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return o;
}

std::map<std::string, Provenance> sweep_provenance(const SweepConfig& cfg) {
  std::map<std::string, Provenance> out;
  for (std::size_t c = 0; c < cfg.conditions.size(); ++c)
    out[cfg.conditions[c].name] = make_provenance(cfg.conditions[c].params, cfg.seed, cfg.trials, std::uint64_t(c) + 1,
                                                  cfg.paired ? 0 : std::uint64_t(c) + 1);
  return out;
}

int assemble(const SweepConfig& cfg, const std::string& out, io::PendingFiles& files) {
  int complete = 0;
  const std::map<std::string, Provenance> provs = sweep_provenance(cfg);
  std::string all = "condition,preset";
  std::vector<std::string> keys;
  for (const Condition& c : cfg.conditions)
    for (const auto& [k, v] : c.settings)
      if (std::find(keys.begin(), keys.end(), k) == keys.end()) keys.push_back(k);
  for (const auto& k : keys) {
    all += ',';
    all += k;
  }
  std::string summary = all + ",experiments,last10_mean_s,last10_median_s,last10_sd_mean_s,stuck,first_trial_mean_s\n";
  all += ',';
  all += trials_header();
  all += '\n';
  const int last_n = std::min(10, cfg.trials);
  for (const Condition& c : cfg.conditions) {
    const std::string dir = out + "/" + c.name;
    std::string prefix = c.name;
    prefix += ',';
    prefix += c.preset;
    for (const auto& k : keys) {
      std::string v;
      for (const auto& [kk, vv] : c.settings)
        if (kk == k) v = vv;
      prefix += ',';
      prefix += v;
    }
    std::string trials = trials_header() + "\n";
    std::vector<std::vector<double>> times;  // [experiment][trial]
    int stuck = 0;
    for (int k = 0; k < cfg.experiments; ++k) {
      std::vector<sim::TrialRecord> rec;
      if (!read_part(part_path(dir, k), k, cfg.trials, provs.at(c.name).digest, rec, c.params.timeout)) continue;
      ++complete;
      std::vector<double> t;
      int late_timeouts = 0;
      for (const auto& r : rec) {
        trials += trial_line(r) + "\n";
        all += prefix + "," + trial_line(r) + "\n";
        t.push_back(r.time_to_goal);
        if (r.trial > cfg.trials - last_n && r.timed_out) ++late_timeouts;
      }
      // Stuck: timed out in at least 8 of the last 10 trials (docs/model.md §N8.7).
      if (late_timeouts * 10 >= 8 * last_n) ++stuck;
      times.push_back(t);
    }
    if (!times.empty()) {
      fs::create_directories(dir);
      files.write(dir + "/trials.csv", trials);
      // Per-experiment mean of the last trials; per-trial s.d. across experiments.
      std::vector<double> last;
      double sd_sum = 0, first = 0;
      for (const auto& t : times) {
        double m = 0;
        for (int n = cfg.trials - last_n; n < cfg.trials; ++n) m += t[std::size_t(n)] / last_n;
        last.push_back(m);
        first += t[0] / double(times.size());
      }
      for (int n = cfg.trials - last_n; n < cfg.trials; ++n) {
        double mean = 0, var = 0;
        for (const auto& t : times) mean += t[std::size_t(n)] / double(times.size());
        for (const auto& t : times) var += (t[std::size_t(n)] - mean) * (t[std::size_t(n)] - mean);
        sd_sum += times.size() > 1 ? std::sqrt(var / double(times.size() - 1)) : 0.0;
      }
      double mean = 0;
      for (double v : last) mean += v / double(last.size());
      std::vector<double> sorted = last;
      std::sort(sorted.begin(), sorted.end());
      const std::size_t m = sorted.size();
      const double median = m % 2 ? sorted[m / 2] : 0.5 * (sorted[m / 2 - 1] + sorted[m / 2]);
      summary += prefix + "," + std::to_string(times.size()) + "," + fmt(mean) + "," + fmt(median) + "," +
                 fmt(sd_sum / last_n) + "," + std::to_string(stuck) + "," + fmt(first) + "\n";
    }
  }
  files.write(out + "/trials_all.csv", all);
  files.write(out + "/summary.csv", summary);
  return complete;
}

MergePlan plan_merge(const SweepConfig& cfg, const std::vector<std::string>& shards) {
  const std::map<std::string, Provenance> provs = sweep_provenance(cfg);
  // Every shard is checked, every part read, before anything is copied.
  MergePlan plan;
  std::map<std::string, fs::path> by_dest;  // destination (relative) -> source
  for (const std::string& s : shards) {
    std::error_code ec;
    if (!fs::is_directory(s, ec)) throw InputError("merge: shard directory '" + io::shown(s, 200) + "' does not exist");
    if (io::directory_in_use(s))
      throw InputError("merge: shard '" + io::shown(s, 200) + "' is in use by a running revreplay (wait for it to finish)");
    if (read_provenance(s).empty())
      throw InputError("merge: shard '" + io::shown(s, 200) + "' has no provenance.json (not a shard of a revreplay sweep, or "
                       "written by an older revreplay)");
    check_provenance(s, provs, "merge");
    for (const Condition& c : cfg.conditions) {
      const fs::path src = fs::path(s) / c.name;
      if (!fs::is_directory(src, ec)) continue;
      for (int k = 0; k < cfg.experiments; ++k) {
        std::vector<sim::TrialRecord> rec;
        read_part(part_path(src.string(), k), k, cfg.trials, provs.at(c.name).digest, rec, c.params.timeout);
      }
      for (const auto& entry : fs::recursive_directory_iterator(src)) {
        const fs::file_status st = entry.symlink_status();
        if (fs::is_directory(st) || entry.path().extension() == ".tmp") continue;
        if (!fs::is_regular_file(st))
          throw InputError("merge: '" + io::shown(entry.path().string(), 200) +
                           "' is not a regular file (a link, a pipe or a device); nothing was written");
        const fs::path rel = fs::relative(entry.path(), src);
        if (rel == "trials.csv") continue;
        const std::string dst = (fs::path(c.name) / rel).string();
        const auto seen = by_dest.find(dst);
        if (seen != by_dest.end()) {
          if (io::file_sha256(seen->second.string()) != io::file_sha256(entry.path().string()))
            throw InputError("merge: '" + entry.path().string() + "' differs from '" + seen->second.string() +
                             "' (the same item in two shards, with different results)");
          continue;
        }
        by_dest[dst] = entry.path();
        plan.copies.emplace_back(entry.path().string(), dst);
      }
    }
  }
  return plan;
}

int apply_merge(const SweepConfig& cfg, const MergePlan& plan, const std::string& out, io::PendingFiles& files,
                const std::atomic<bool>& stop) {
  write_provenance(out, sweep_provenance(cfg));
  for (const auto& [src, rel] : plan.copies) {
    if (stop.load()) throw interrupt::interrupted();
    const fs::path dst = fs::path(out) / rel;
    fs::create_directories(dst.parent_path());
    const std::string tmp = dst.string() + ".tmp";
    fs::copy_file(src, tmp, fs::copy_options::overwrite_existing);
    fs::rename(tmp, dst);
  }
  if (stop.load()) throw interrupt::interrupted();
  return assemble(cfg, out, files);
}

}  // namespace revreplay::experiment
