// Resolving a parameter set: preset (models/<name>.ini, embedded in the binary, or a path) ->
// extra config files -> --set key=value overrides -> named command-line options. Config files
// are read with Boost.Program_options; every rejected input names the file, line, key, value and
// the allowed range (InputError, exit code 2).
#pragma once

#include <string>
#include <utility>
#include <vector>

#include "model/params.hpp"

namespace revreplay::io {

struct ResolvedConfig {
  model::Params params;
  std::string preset;                                 // name or path
  std::vector<std::pair<std::string, std::string>> overrides;  // in application order
};

// One `key = value` line of an .ini text ("section.key"), with its line number.
struct IniEntry {
  std::string key, value;
  int line = 0;
};
// Parses an .ini text with Boost.Program_options (syntax errors name the line); keys are not
// checked against the parameter table.
std::vector<IniEntry> parse_ini(const std::string& text, const std::string& where);
// The whole file; InputError if it is not a readable regular file (a directory, a device...).
std::string read_file(const std::string& path, const std::string& what);
std::string trim_copy(const std::string& s);

// The text of a named preset ("reference", "paper"), or empty if unknown.
std::string embedded_preset(const std::string& name);
std::vector<std::string> preset_names();

// Apply an .ini text to p. `where` names the source for messages ("models/paper.ini").
void apply_ini(model::Params& p, const std::string& text, const std::string& where);
// Apply "key=value".
void apply_override(model::Params& p, const std::string& assignment, const std::string& where);
// Preset by name or path; then overrides (each "key=value"); then validate() unless told not to
// (the caller applies more overrides first).
ResolvedConfig resolve(const std::string& preset, const std::vector<std::string>& overrides,
                       bool validate = true);

// key = value lines of every parameter, grouped by section (the manifest and --print-config).
std::string to_ini(const model::Params& p);

}  // namespace revreplay::io
