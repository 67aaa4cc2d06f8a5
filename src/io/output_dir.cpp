#include "io/output_dir.hpp"

#include <fcntl.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <random>
#include <set>
#include <system_error>

#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "io/integrity.hpp"
#include "io/manifest.hpp"
#include "version.hpp"

namespace revreplay::io {
namespace fs = std::filesystem;

namespace {

constexpr const char* kLockName = ".revreplay.lock";
constexpr const char* kProbeName = ".revreplay_write_test";
constexpr const char* kMarkerFormat = "revreplay-output-1";
constexpr int kMaxListed = 5;  // foreign entries named in a refusal

// Opens and locks DIR/.revreplay.lock; -1 if another process holds it (its pid in `who`). The
// file is unlinked by its holder on exit, so a lock taken on a file that has meanwhile been
// unlinked or replaced is dropped and taken again on the file now at the path.
int take_lock(const std::string& lock, std::string& who) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC | O_NOFOLLOW, 0644);
    if (fd < 0) return -2;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      char buf[256] = {};
      const ssize_t got = ::pread(fd, buf, sizeof buf - 1, 0);
      ::close(fd);
      who = got > 0 ? std::string(buf, std::size_t(got)) : std::string("another process");
      while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
      return -1;
    }
    struct stat held {}, now {};
    if (::fstat(fd, &held) == 0 && ::stat(lock.c_str(), &now) == 0 && held.st_ino == now.st_ino && held.st_dev == now.st_dev)
      return fd;
    ::close(fd);
  }
  return -2;
}

bool lock_held(const fs::path& lock) {
  const int fd = ::open(lock.c_str(), O_RDONLY | O_CLOEXEC | O_NOFOLLOW);
  if (fd < 0) return false;
  const bool busy = ::flock(fd, LOCK_SH | LOCK_NB) != 0;
  ::close(fd);
  return busy;
}

std::string read_small(const fs::path& p) {
  std::error_code ec;
  if (!fs::is_regular_file(fs::symlink_status(p, ec)) || fs::file_size(p, ec) > (1u << 20)) return "";
  std::FILE* f = std::fopen(p.c_str(), "rb");
  if (!f) return "";
  std::string s;
  char buf[4096];
  std::size_t n;
  while ((n = std::fread(buf, 1, sizeof buf, f)) > 0) s.append(buf, n);
  std::fclose(f);
  return s;
}

nlohmann::json parse_object(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, /*allow_exceptions=*/false);
  return j.is_object() ? j : nlohmann::json();
}

// The condition directories a sweep or merge output names in its provenance.json.
std::set<std::string> condition_names(const fs::path& dir) {
  std::set<std::string> out;
  const nlohmann::json j = parse_object(read_small(dir / "provenance.json"));
  if (j.is_object() && j.contains("conditions") && j["conditions"].is_object())
    for (const auto& item : j["conditions"].items()) out.insert(item.key());
  return out;
}

bool is_digits(const std::string& s) {
  return !s.empty() && std::all_of(s.begin(), s.end(), [](char c) { return c >= '0' && c <= '9'; });
}
bool starts(const std::string& s, const std::string& p) { return s.rfind(p, 0) == 0; }
bool ends(const std::string& s, const std::string& x) {
  return s.size() >= x.size() && s.compare(s.size() - x.size(), x.size(), x) == 0;
}
std::string untmp(const std::string& s) { return ends(s, ".tmp") ? s.substr(0, s.size() - 4) : s; }

// "exp_<digits><suffix>" for one of the suffixes.
bool exp_file(const std::string& name, std::initializer_list<const char*> suffixes) {
  if (!starts(name, "exp_")) return false;
  for (const char* sfx : suffixes) {
    const std::string x(sfx);
    if (ends(name, x) && name.size() > 4 + x.size() && is_digits(name.substr(4, name.size() - 4 - x.size()))) return true;
  }
  return false;
}

// What lives where in revreplay's outputs (every command's files, docs/cli.md).
enum class Place { root, parts, trajectories, weights, activity, figures, condition };

bool revreplay_file(Place place, const std::string& raw) {
  const std::string n = untmp(raw);
  switch (place) {
    case Place::root: {
      static const std::set<std::string> names = {
          "manifest.json", "provenance.json", "trials.csv", "trials_all.csv", "summary.csv", "failures.csv",
          "accuracy.csv", "accuracy.json", "replay_events.csv", "timing.csv", "stats.json", "trace.h5",
          "rates.csv", "currents.csv", "psi.csv", "stp_d.csv", "stp_f.csv", "place_input.csv", "action_mean.csv",
          "action.csv", "weights_final.csv", "elig_final.csv", "events.csv", kMarkerName, kLockName, kProbeName};
      if (names.count(n)) return true;
      auto numbered = [&](const char* pre, const char* post) {
        return starts(n, pre) && ends(n, post) && n.size() > std::string(pre).size() + std::string(post).size() &&
               is_digits(n.substr(std::string(pre).size(), n.size() - std::string(pre).size() - std::string(post).size()));
      };
      if (numbered("manifest_shard", ".json") || numbered("failures_shard", ".csv")) return true;
      return (starts(n, "raster_") || starts(n, "weights_t") || starts(n, "elig_t")) && ends(n, ".csv");
    }
    case Place::parts: return exp_file(n, {".csv"});
    case Place::trajectories: return exp_file(n, {".csv", "_events.csv"});
    case Place::weights: {
      const auto t = n.find("_trial_");
      return t != std::string::npos && exp_file(n.substr(0, t) + ".csv", {".csv"}) && ends(n, ".csv") &&
             is_digits(n.substr(t + 7, n.size() - t - 7 - 4));
    }
    case Place::activity: return n == "cells.csv" || exp_file(n, {".csv", "_events.csv", ".h5"});
    case Place::figures: return ends(n, ".png") || ends(n, ".svg") || ends(n, ".csv") || ends(n, ".pdf");
    case Place::condition: return n == "trials.csv";
  }
  return false;
}

// The place of a subdirectory `name` inside a directory of place `parent` (false: none).
bool subplace(Place parent, const std::string& name, const std::set<std::string>& conditions, Place& out) {
  if (parent != Place::root && parent != Place::condition) return false;
  if (name == "parts") out = Place::parts;
  else if (name == "trajectories") out = Place::trajectories;
  else if (name == "weights") out = Place::weights;
  else if (name == "activity") out = Place::activity;
  else if (parent == Place::root && name == "figures") out = Place::figures;
  else if (parent == Place::root && conditions.count(name)) out = Place::condition;
  else return false;
  return true;
}

struct Survey {
  std::vector<std::string> foreign;  // relative paths revreplay did not write
  std::string busy;                  // a lock below that another process holds
  std::string nested;                // another output inside
};

void survey(const fs::path& dir, const std::string& rel, Place place, const std::set<std::string>& conditions, Survey& s) {
  std::error_code ec;
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    const std::string name = e.path().filename().string();
    const std::string r = rel.empty() ? name : rel + "/" + name;
    const fs::file_status st = e.symlink_status(ec);
    if (place != Place::root && (name == kLockName || name == kMarkerName)) {
      if (name == kLockName && lock_held(e.path())) s.busy = r;
      else if (s.nested.empty()) s.nested = rel;
      continue;
    }
    if (place == Place::root && name == kStagingName && fs::is_directory(st)) continue;  // a killed run's staging
    Place sub{};
    if (fs::is_directory(st) && subplace(place, name, conditions, sub)) {
      survey(e.path(), r, sub, conditions, s);
      continue;
    }
    if (fs::is_regular_file(st) && revreplay_file(place, name)) continue;
    if (fs::is_directory(st)) {  // not revreplay's: is it another output, or one being written?
      if (lock_held(e.path() / kLockName)) s.busy = r + "/" + kLockName;
      else if (fs::exists(fs::symlink_status(e.path() / kMarkerName, ec)) && s.nested.empty()) s.nested = r;
    }
    s.foreign.push_back(r + (fs::is_directory(st) ? "/" : fs::is_symlink(st) ? " (a symbolic link)" : ""));
  }
}

// Whether `inner` is `outer` or lies below it (both made absolute, symlinks resolved).
bool inside(const std::string& inner, const fs::path& outer) {
  std::error_code ec;
  const fs::path a = fs::weakly_canonical(fs::absolute(inner, ec), ec);
  if (ec) return false;
  auto i = a.begin();
  for (auto o = outer.begin(); o != outer.end(); ++o, ++i)
    if (i == a.end() || *i != *o) return false;
  return true;
}

std::string owner_id() {
  std::random_device rd;  // not a result: only names the writer
  char buf[33];
  std::snprintf(buf, sizeof buf, "%08x%08x%08x%08x", rd(), rd(), rd(), rd());
  return buf;
}

}  // namespace

std::string output_command(const std::string& dir) {
  const fs::path d(dir);
  std::error_code ec;
  if (fs::exists(fs::symlink_status(d / kMarkerName, ec))) {
    const nlohmann::json m = parse_object(read_small(d / kMarkerName));
    if (m.is_object() && m.value("format", std::string()) == kMarkerFormat && m.contains("command") && m["command"].is_string())
      return m["command"].get<std::string>();
    return "?";  // a damaged marker
  }
  const nlohmann::json man = parse_object(read_small(d / "manifest.json"));
  if (man.is_object() && man.value("tool", std::string()) == "revreplay" && man.contains("command") && man["command"].is_string())
    return man["command"].get<std::string>();
  const nlohmann::json prov = parse_object(read_small(d / "provenance.json"));
  if (prov.is_object() && prov.value("format", std::string()) == "revreplay-provenance-1" && prov.contains("conditions") &&
      prov["conditions"].is_object())
    return prov["conditions"].size() == 1 && prov["conditions"].contains("run") ? "run" : "sweep";
  return "";
}

OutputDir::OutputDir(const std::string& dir, Mode mode, OutputClaim claim) : dir_(dir), claim_(std::move(claim)), mode_(mode) {
  const std::string& option = claim_.option;
  if (dir.empty()) throw InputError(option + " is required");
  const std::string shown_dir = "'" + shown(dir, 200) + "'";
  std::error_code ec;
  const bool existed = fs::exists(dir, ec);
  if (existed && !fs::is_directory(dir, ec)) throw InputError(option + " " + shown_dir + " exists and is not a directory");
  // Inputs inside the directory would be deleted (force) or mixed with the outputs.
  const fs::path canon_dir = existed ? fs::canonical(dir, ec) : fs::weakly_canonical(fs::absolute(dir, ec), ec);
  for (const std::string& in : claim_.inputs)
    if (!in.empty() && inside(in, canon_dir))
      throw InputError(option + " " + shown_dir + " holds the input '" + shown(in, 200) +
                       "'; write the outputs elsewhere (nothing was changed)");
  if (!existed) {
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
      throw InputError(option + " " + shown_dir + ": cannot create directory (" + ec.message() + ")");
    created_ = true;
  }
  std::string who;
  fd_ = take_lock(dir + "/" + kLockName, who);
  if (fd_ == -2) {
    fd_ = -1;
    if (created_) fs::remove(dir, ec);
    throw InputError(option + " " + shown_dir + ": directory is not writable (or the disk is full)");
  }
  if (fd_ == -1)
    throw InputError(option + " " + shown_dir + " is in use by another revreplay process (" + shown(who, 120) +
                     "); wait for it to finish or choose another directory");
  auto refuse = [&](const std::string& why) {
    release();  // the directory is left exactly as it was
    throw InputError(option + " " + shown_dir + " " + why);
  };
  // A killed process's staging directory and write probe are ours: gone first.
  fs::remove_all(fs::path(dir) / kStagingName, ec);
  fs::remove(fs::path(dir) / kProbeName, ec);
  bool has_other = false;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != kLockName) has_other = true;
  const std::string command = has_other ? output_command(dir) : "";
  if (mode == Mode::fresh && has_other)
    refuse(claim_.resumable ? "is not empty: give --resume to continue the run in it, --force to replace it (a revreplay "
                              "output only), or another directory"
                            : "is not empty: give --force to replace it (a revreplay output only), or another directory");
  if (mode == Mode::resume && has_other) {
    if (command.empty())
      refuse("is not a revreplay output (no " + std::string(kMarkerName) + "): --resume continues a " + claim_.command +
             " in its own output directory; nothing was changed");
    if (command != claim_.command)
      refuse("is the output of `revreplay " + shown(command) + "`, not of `revreplay " + claim_.command +
             "`: --resume continues a " + claim_.command + " in its own output directory; nothing was changed");
    if (!fs::exists(fs::path(dir) / "provenance.json", ec))
      for (const auto& e : fs::directory_iterator(dir, ec)) {
        const std::string n = e.path().filename().string();
        if (n != kLockName && n != kMarkerName && !(fs::is_directory(e.path(), ec) && fs::is_empty(e.path(), ec)))
          refuse("holds '" + shown(n) + "' but no provenance.json: it cannot be checked to belong to this " +
                 claim_.command + "; nothing was changed");
      }
  }
  if (mode == Mode::force && has_other) {
    if (command.empty())
      refuse("is not a revreplay output (no " + std::string(kMarkerName) +
             "): --force replaces only an empty directory or one that revreplay wrote; nothing was deleted");
    if (command == "?") refuse("has a damaged " + std::string(kMarkerName) + ": --force will not replace it; nothing was deleted");
    Survey s;
    survey(dir, "", Place::root, condition_names(dir), s);
    if (!s.busy.empty())
      refuse("holds '" + shown(s.busy, 200) + "', held by a running revreplay: --force waits for no one; nothing was deleted");
    if (!s.nested.empty())
      refuse("holds another revreplay output, '" + shown(s.nested, 200) + "'; nothing was deleted");
    if (!s.foreign.empty()) {
      std::string list;
      for (std::size_t i = 0; i < s.foreign.size() && i < std::size_t(kMaxListed); ++i)
        list += (i ? ", '" : "'") + shown(s.foreign[i], 120) + "'";
      if (s.foreign.size() > std::size_t(kMaxListed)) list += " and " + std::to_string(s.foreign.size() - kMaxListed) + " more";
      refuse("holds files revreplay did not write (" + list +
             "): --force deletes only revreplay's own outputs; move them away or choose another directory; nothing was deleted");
    }
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.path().filename() != kLockName) replace_.push_back(e.path().filename().string());
  }
  if (mode == Mode::resume) keep_ = true;
  // Who holds the lock, for the message a second process gets.
  const std::string me = "pid " + std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t w = ::pwrite(fd_, me.data(), me.size(), 0);
    (void)w;
  }
  // A probe that the directory takes files (a full disk shows here, before any work).
  const std::string probe = dir + "/" + kProbeName;
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  bool ok = f && std::fwrite("x", 1, 1, f) == 1;
  if (f) ok = (std::fclose(f) == 0) && ok;
  fs::remove(probe, ec);
  if (!ok) {
    release();
    if (created_) fs::remove_all(dir, ec);
    throw InputError(option + " " + shown_dir + ": directory is not writable (or the disk is full)");
  }
  out_ = dir_;
  if (claim_.staged) {
    out_ = dir_ + "/" + kStagingName;
    fs::create_directory(out_, ec);
    if (ec) {
      release();
      if (created_) fs::remove_all(dir, ec);
      throw InputError(option + " " + shown_dir + ": cannot create " + kStagingName + " (" + ec.message() + ")");
    }
    return;
  }
  // Not staged: the old contents go now (everything above has been checked), the marker comes.
  for (const auto& n : replace_) fs::remove_all(fs::path(dir_) / n, ec);
  replace_.clear();
  if (mode != Mode::resume || !fs::exists(fs::path(dir_) / kMarkerName, ec)) write_marker(dir_);
}

void OutputDir::write_marker(const std::string& where) const {
  Json m;
  m.str("format", kMarkerFormat)
      .str("command", claim_.command)
      .str("version", kVersion)
      .str("git_revision", kGitRevision)
      .str("owner", owner_id())
      .integer("pid", ::getpid())
      .str("created_at", now_utc());
  write_text(where + "/" + kMarkerName, m.dump() + "\n");
}

void OutputDir::commit() {
  if (!claim_.staged) {
    committed_ = true;
    return;
  }
  write_marker(out_);
  if (!interrupt::commit()) interrupt::throw_if_set();
  // Past the commit point: signals are ignored while the old outputs go and the new ones come.
  for (const auto& n : replace_) fs::remove_all(fs::path(dir_) / n);
  std::vector<fs::path> staged;
  for (const auto& e : fs::directory_iterator(out_)) staged.push_back(e.path());
  for (const fs::path& p : staged) fs::rename(p, fs::path(dir_) / p.filename());
  fs::remove(out_);
  committed_ = true;
}

void OutputDir::release() {
  if (fd_ < 0) return;
  std::error_code ec;
  fs::remove(dir_ + "/" + kLockName, ec);  // unlinked while still held (see take_lock)
  ::close(fd_);
  fd_ = -1;
}

OutputDir::~OutputDir() {
  std::error_code ec;
  if (claim_.staged && !committed_ && !out_.empty()) fs::remove_all(out_, ec);
  const bool discard = !committed_ && !keep_ && !claim_.staged;
  if (discard)
    for (const auto& e : fs::directory_iterator(dir_, ec))
      if (e.path().filename() != kLockName) fs::remove_all(e.path(), ec);
  release();
  if (!committed_ && created_ && fs::is_empty(dir_, ec)) fs::remove(dir_, ec);
}

}  // namespace revreplay::io
