#include "io/manifest.hpp"

#include <sundials/sundials_config.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "common/errors.hpp"
#include "io/csv.hpp"
#include "io/integrity.hpp"
#include "version.hpp"

namespace revreplay::io {

std::string Json::quote(const std::string& s) {
  std::string o = "\"";
  for (unsigned char c : s) {
    switch (c) {
      case '"': o += "\\\""; break;
      case '\\': o += "\\\\"; break;
      case '\n': o += "\\n"; break;
      case '\t': o += "\\t"; break;
      case '\r': o += "\\r"; break;
      default:
        if (c < 0x20) {
          char b[8];
          std::snprintf(b, sizeof b, "\\u%04x", c);
          o += b;
        } else {
          o += char(c);
        }
    }
  }
  return o + "\"";
}

Json& Json::str(const std::string& k, const std::string& v) { items_.emplace_back(k, quote(v)); return *this; }
Json& Json::num(const std::string& k, double v) {
  std::string s;
  if (std::isfinite(v)) append_number(s, v);
  else s = "null";
  items_.emplace_back(k, s);
  return *this;
}
Json& Json::integer(const std::string& k, long long v) { items_.emplace_back(k, std::to_string(v)); return *this; }
Json& Json::boolean(const std::string& k, bool v) { items_.emplace_back(k, v ? "true" : "false"); return *this; }
Json& Json::raw(const std::string& k, const std::string& j) { items_.emplace_back(k, j); return *this; }
Json& Json::strings(const std::string& k, const std::vector<std::string>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) s += (i ? ", " : "") + quote(v[i]);
  items_.emplace_back(k, s + "]");
  return *this;
}

Json& Json::numbers(const std::string& k, const std::vector<double>& v) {
  std::string s = "[";
  for (std::size_t i = 0; i < v.size(); ++i) {
    if (i) s += ", ";
    if (std::isfinite(v[i])) append_number(s, v[i]);
    else s += "null";
  }
  items_.emplace_back(k, s + "]");
  return *this;
}

std::string Json::dump(int indent) const {
  const std::string pad(std::size_t(indent + 2), ' ');
  std::string o = "{\n";
  for (std::size_t i = 0; i < items_.size(); ++i) {
    std::string v = items_[i].second;
    // Re-indent nested objects.
    std::string nested;
    for (char c : v) {
      nested += c;
      if (c == '\n') nested += std::string(std::size_t(indent + 2), ' ');
    }
    o += pad + quote(items_[i].first) + ": " + nested + (i + 1 < items_.size() ? ",\n" : "\n");
  }
  return o + std::string(std::size_t(indent), ' ') + "}";
}

std::string params_json(const model::Params& p) {
  Json j;
  for (const auto& s : model::param_table()) {
    if (s.kind == model::Kind::real) j.num(s.key, s.get(p));
    else if (s.kind == model::Kind::integer) j.integer(s.key, static_cast<long long>(s.get(p)));  // not 1e+06
    else if (s.kind == model::Kind::boolean) j.boolean(s.key, s.get(p) != 0);
    else j.str(s.key, model::format_value(s, p));
  }
  return j.dump();
}

std::string stats_json(const integrate::Stats& s) {
  Json j;
  j.integer("steps", s.steps)
      .integer("rhs_evals", s.rhs_evals)
      .integer("error_test_failures", s.error_test_failures)
      .integer("nonlinear_iterations", s.nonlinear_iterations)
      .integer("nonlinear_failures", s.nonlinear_failures)
      .integer("linear_iterations", s.linear_iterations)
      .integer("preconditioner_setups", s.preconditioner_setups)
      .integer("root_evals", s.root_evals)
      .integer("resets", s.resets);
  if (s.seconds > 0) {
    j.integer("entries", s.entries)
        .integer("psi_events", s.psi_events)
        .integer("clip_events", s.clip_events)
        .integer("closed_form_clips", s.closed_form_clips)
        .num("mean_state_size", s.state_seconds / s.seconds);
  }
  return j.dump();
}

std::string now_utc() {
  const std::time_t t = std::chrono::system_clock::to_time_t(std::chrono::system_clock::now());
  std::tm tm{};
  gmtime_r(&t, &tm);
  char b[32];
  std::strftime(b, sizeof b, "%Y-%m-%dT%H:%M:%SZ", &tm);
  return b;
}

std::string build_info_json() {
  Json j;
  j.str("version", kVersion)
      .str("git_revision", kGitRevision)
      .str("compiler", __VERSION__)
      .str("sundials", SUNDIALS_VERSION)
#ifdef NDEBUG
      .boolean("ndebug", true)
#endif
      ;
  return j.dump();
}

namespace {

constexpr const char* kSealKey = "manifest_sha256";

std::string canonical_digest(nlohmann::json j) {
  j.erase(kSealKey);
  return sha256_hex(j.dump());
}

}  // namespace

std::string seal(const std::string& text) {
  const nlohmann::json j = nlohmann::json::parse(text);
  std::string body = text;
  while (!body.empty() && (body.back() == '\n' || body.back() == ' ')) body.pop_back();
  if (body.empty() || body.back() != '}' || !j.is_object()) throw std::logic_error("seal: not a JSON object");
  body.pop_back();
  return body + (j.empty() ? "" : ",") + "\"" + kSealKey + "\":\"" + canonical_digest(j) + "\"}\n";
}

void check_seal(const std::string& text, const std::string& where) {
  const nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (!j.is_object()) throw InputError(where + ": not a JSON object (not a revreplay manifest)");
  const auto it = j.find(kSealKey);
  if (it == j.end() || !it->is_string())
    throw InputError(where + ": no \"" + std::string(kSealKey) +
                     "\" (written by revreplay before 0.5, whose manifests cannot be checked and whose argv may hold "
                     "abbreviated options); run the recorded command yourself");
  const std::string now = canonical_digest(j);
  if (it->get<std::string>() != now)
    throw InputError(where + ": the manifest has been changed since it was written (manifest_sha256 " +
                     shown(it->get<std::string>().substr(0, 16)) + "... recorded, " + now.substr(0, 16) + "... now); nothing was run");
}

namespace {

void write_tmp(const std::string& tmp, const std::string& text) {
  std::FILE* f = std::fopen(tmp.c_str(), "wb");
  if (!f) throw std::runtime_error("cannot write '" + tmp + "'");
  const bool ok = std::fwrite(text.data(), 1, text.size(), f) == text.size();
  if (std::fclose(f) != 0 || !ok) {
    std::error_code ec;
    std::filesystem::remove(tmp, ec);
    throw std::runtime_error("write to '" + tmp + "' failed (disk full?)");
  }
}

}  // namespace

void write_text(const std::string& path, const std::string& text) {
  const std::string tmp = path + ".tmp";
  write_tmp(tmp, text);
  std::filesystem::rename(tmp, path);
}

PendingFiles::~PendingFiles() {
  std::error_code ec;
  for (const auto& p : paths_) std::filesystem::remove(p + ".tmp", ec);
}

void PendingFiles::write(const std::string& path, const std::string& text) {
  write_tmp(path + ".tmp", text);
  paths_.push_back(path);
}

void PendingFiles::commit() {
  for (const auto& p : paths_) std::filesystem::rename(p + ".tmp", p);
  paths_.clear();
}

}  // namespace revreplay::io
