// manifest.json: enough to rerun an output directory — the tool version and git revision, the
// command line, the fully resolved configuration, seeds, input files with their checksums, and
// what the integrator did.
#pragma once

#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "integrate/integrator.hpp"
#include "io/config.hpp"

namespace revreplay::io {

// A minimal JSON object builder (insertion order kept).
class Json {
 public:
  Json& str(const std::string& key, const std::string& v);
  Json& num(const std::string& key, double v);
  Json& integer(const std::string& key, long long v);
  Json& boolean(const std::string& key, bool v);
  Json& raw(const std::string& key, const std::string& json);  // a nested value
  Json& strings(const std::string& key, const std::vector<std::string>& v);
  Json& numbers(const std::string& key, const std::vector<double>& v);
  std::string dump(int indent = 0) const;
  static std::string quote(const std::string& s);

 private:
  std::vector<std::pair<std::string, std::string>> items_;
};

// {"key": value, ...} of every parameter (numbers as numbers, choices as strings).
std::string params_json(const model::Params& p);
std::string stats_json(const integrate::Stats& s);
std::string now_utc();
std::string build_info_json();

// A manifest's text with its own digest added as the last key, "manifest_sha256": the SHA-256 of
// the manifest without that key, in canonical form (keys sorted, no spaces; nlohmann-json). rerun
// refuses a manifest whose digest does not match (check_seal: InputError naming `where`).
std::string seal(const std::string& manifest_json);
void check_seal(const std::string& manifest_json, const std::string& where);

// Write atomically (tmp + rename).
void write_text(const std::string& path, const std::string& text);

// Files that belong together (a run's trials.csv and manifest.json): each is written now as
// `path.tmp`, and commit() renames them all into place (after the commit point,
// common/interrupt.hpp); without commit() the destructor removes the .tmp files.
class PendingFiles {
 public:
  PendingFiles() = default;
  PendingFiles(const PendingFiles&) = delete;
  PendingFiles& operator=(const PendingFiles&) = delete;
  ~PendingFiles();
  void write(const std::string& path, const std::string& text);
  void commit();

 private:
  std::vector<std::string> paths_;
};

}  // namespace revreplay::io
