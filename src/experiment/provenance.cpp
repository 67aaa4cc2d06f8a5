#include "experiment/provenance.hpp"

#include <filesystem>
#include <nlohmann/json.hpp>

#include "common/errors.hpp"
#include "io/config.hpp"
#include "io/integrity.hpp"
#include "io/manifest.hpp"
#include "version.hpp"

namespace revreplay::experiment {
namespace fs = std::filesystem;

namespace {
constexpr const char* kFormat = "revreplay-provenance-1";
}

Provenance make_provenance(const model::Params& p, std::uint64_t seed, int trials, std::uint64_t condition,
                           std::uint64_t shared_condition, const Items& run_items) {
  Provenance v;
  v.items.emplace_back("revreplay.version", kVersion);
  v.items.emplace_back("revreplay.git_revision", kGitRevision);
  v.items.emplace_back("run.seed", std::to_string(seed));
  v.items.emplace_back("run.trials", std::to_string(trials));
  v.items.emplace_back("run.condition_stream", std::to_string(condition));
  v.items.emplace_back("run.shared_stream", std::to_string(shared_condition));
  v.items.insert(v.items.end(), run_items.begin(), run_items.end());
  for (const auto& s : model::param_table()) v.items.emplace_back(s.key, model::format_value(s, p));
  std::string text;
  for (const auto& [k, val] : v.items) text += k + "=" + val + "\n";
  v.digest = io::sha256_hex(text);
  return v;
}

std::string first_difference(const Provenance& there, const Provenance& now) {
  if (there.digest == now.digest) return "";
  std::map<std::string, std::string> a(there.items.begin(), there.items.end());
  std::string first;
  int more = 0;
  auto note = [&](const std::string& k, const std::string& x, const std::string& y) {
    if (first.empty()) first = k + " = " + io::shown(x) + " there, " + io::shown(y) + " now";
    else ++more;
  };
  for (const auto& [k, v] : now.items) {
    const auto it = a.find(k);
    if (it == a.end()) note(k, "(absent)", v);
    else if (it->second != v) note(k, it->second, v);
    if (it != a.end()) a.erase(it);
  }
  for (const auto& [k, v] : a) note(k, v, "(absent)");
  if (first.empty()) first = "the digests differ (" + there.digest.substr(0, 12) + " there, " + now.digest.substr(0, 12) + " now)";
  if (more > 0) first += " (and " + std::to_string(more) + " more difference" + (more > 1 ? "s" : "") + ")";
  return first;
}

void write_provenance(const std::string& dir, const std::map<std::string, Provenance>& conditions) {
  nlohmann::ordered_json j;
  j["format"] = kFormat;
  nlohmann::ordered_json conds = nlohmann::ordered_json::object();
  for (const auto& [name, p] : conditions) {
    nlohmann::ordered_json c;
    c["config_sha256"] = p.digest;
    nlohmann::ordered_json items = nlohmann::ordered_json::object();
    for (const auto& [k, v] : p.items) items[k] = v;
    c["items"] = items;
    conds[name] = c;
  }
  j["conditions"] = conds;
  io::write_text(dir + "/provenance.json", j.dump(1) + "\n");
}

std::map<std::string, Provenance> read_provenance(const std::string& dir) {
  std::map<std::string, Provenance> out;
  const std::string path = dir + "/provenance.json";
  std::error_code ec;
  if (!fs::exists(path, ec)) return out;
  const std::string text = io::read_file(path, "provenance file");
  nlohmann::json j;
  try {
    j = nlohmann::json::parse(text);
    if (j.value("format", std::string()) != kFormat) throw InputError(path + ": not a revreplay provenance file (format)");
    for (const auto& [name, c] : j.at("conditions").items()) {
      Provenance p;
      p.digest = c.at("config_sha256").get<std::string>();
      for (const auto& [k, v] : c.at("items").items()) p.items.emplace_back(k, v.get<std::string>());
      out[name] = p;
    }
  } catch (const nlohmann::json::exception& e) {
    throw InputError(path + ": unreadable provenance (" + std::string(e.what()) + ")");
  }
  return out;
}

void check_provenance(const std::string& dir, const std::map<std::string, Provenance>& conditions,
                      const std::string& what) {
  const std::map<std::string, Provenance> there = read_provenance(dir);
  // Nothing recorded (a new directory, resumed from the start as a requeued job does): every
  // part found is still checked against its own digest.
  if (there.empty()) return;
  // The same conditions, no more and no fewer: a directory holds one sweep.
  for (const auto& [name, p] : there)
    if (!conditions.count(name))
      throw InputError(what + ": '" + dir + "' holds condition '" + io::shown(name, 120) +
                       "', which this sweep does not have (another grid or sweep file); nothing was changed");
  for (const auto& [name, p] : conditions)
    if (!there.count(name))
      throw InputError(what + ": this sweep's condition '" + io::shown(name, 120) + "' is not in '" + dir +
                       "' (another grid or sweep file); nothing was changed");
  for (const auto& [name, p] : there) {
    const auto it = conditions.find(name);
    const std::string d = first_difference(p, it->second);
    if (!d.empty())
      throw InputError(what + ": '" + dir + "' holds results of another configuration" +
                       (conditions.size() > 1 ? " (condition " + name + ")" : std::string()) + ": " + d +
                       "; nothing was changed");
  }
}

}  // namespace revreplay::experiment
