#include "io/config.hpp"

#include <boost/program_options.hpp>
#include <filesystem>
#include <fstream>
#include <map>
#include <sstream>

#include "common/errors.hpp"
#include "io/integrity.hpp"
#include "io/presets_embedded.hpp"

namespace po = boost::program_options;

namespace revreplay::io {
namespace {

std::string trim(const std::string& s) {
  const auto b = s.find_first_not_of(" \t\r\n");
  if (b == std::string::npos) return "";
  const auto e = s.find_last_not_of(" \t\r\n");
  return s.substr(b, e - b + 1);
}

struct Line {
  std::string key;
  int line;
};

// A pre-scan with Boost's config syntax ([section], key = value, # comments) that records the
// line of every key and rejects what Boost would reject, with the line number.
std::vector<Line> scan(const std::string& text, const std::string& where) {
  check_text_encoding(text, where);
  std::vector<Line> out;
  std::istringstream is(text);
  std::string raw, section;
  int n = 0;
  while (std::getline(is, raw)) {
    ++n;
    std::string s = raw;
    if (const auto h = s.find('#'); h != std::string::npos) s = s.substr(0, h);
    s = trim(s);
    if (s.empty()) continue;
    if (s.front() == '[') {
      if (s.back() != ']' || s.size() < 3)
        throw InputError(where + ":" + std::to_string(n) + ": malformed section header '" + shown(trim(raw)) + "'");
      const std::string inner = s.substr(1, s.size() - 2);
      if (trim(inner) != inner || inner.find_first_of(" \t") != std::string::npos)
        throw InputError(where + ":" + std::to_string(n) + ": section header '" + shown(trim(raw)) +
                         "' has spaces in its name; write [" + shown(trim(inner)) + "]");
      // (Boost adds no dot after a name that ends in one, so '[condition.]' would read its keys
      // as another section's: a name part may not be empty.)
      if (inner.front() == '.' || inner.back() == '.' || inner.find("..") != std::string::npos)
        throw InputError(where + ":" + std::to_string(n) + ": section header '" + shown(trim(raw)) +
                         "' has an empty name part (write e.g. [condition.NAME])");
      section = inner + ".";
      continue;
    }
    if (n == 1 && raw.rfind("\xEF\xBB\xBF", 0) == 0)
      throw InputError(where + ":1: the file starts with a byte-order mark ('" + shown(trim(raw)) +
                       "'); save it as UTF-8 without a BOM");
    const auto eq = s.find('=');
    if (eq == std::string::npos)
      throw InputError(where + ":" + std::to_string(n) + ": expected 'key = value', got '" + shown(trim(raw)) + "'");
    const std::string key = trim(s.substr(0, eq));
    if (key.empty()) throw InputError(where + ":" + std::to_string(n) + ": missing key before '='");
    out.push_back({section + key, n});
  }
  return out;
}


}  // namespace

std::string embedded_preset(const std::string& name) {
  for (const auto& [n, text] : kEmbeddedPresets)
    if (name == n) return std::string(text);
  return "";
}

std::vector<std::string> preset_names() {
  std::vector<std::string> v;
  for (const auto& [n, text] : kEmbeddedPresets) v.emplace_back(n);
  return v;
}

std::vector<IniEntry> parse_ini(const std::string& text, const std::string& where) {
  const std::vector<Line> lines = scan(text, where);
  std::map<std::string, int> seen;
  for (const Line& l : lines) {
    if (const auto it = seen.find(l.key); it != seen.end())
      throw InputError(where + ":" + std::to_string(l.line) + ": key '" + shown(l.key) + "' repeats line " +
                       std::to_string(it->second));
    seen[l.key] = l.line;
  }
  std::istringstream is(text);
  po::parsed_options parsed(nullptr);
  try {
    parsed = po::parse_config_file(is, po::options_description(), /*allow_unregistered=*/true);
  } catch (const po::error& e) {
    throw InputError(where + ": " + e.what());
  }
  std::vector<IniEntry> out;
  std::size_t cursor = 0;
  for (const auto& opt : parsed.options) {
    int line = 0;
    for (std::size_t i = cursor; i < lines.size(); ++i)
      if (lines[i].key == opt.string_key) {
        line = lines[i].line;
        cursor = i + 1;
        break;
      }
    out.push_back({opt.string_key, opt.value.empty() ? "" : trim(opt.value.front()), line});
  }
  return out;
}

std::string trim_copy(const std::string& s) { return trim(s); }

std::string read_file(const std::string& path, const std::string& what) {
  check_input_file(path, what);
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(what + " '" + path + "' cannot be opened");
  std::ostringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

void apply_ini(model::Params& p, const std::string& text, const std::string& where) {
  for (const IniEntry& e : parse_ini(text, where)) {
    const std::string at = where + ":" + std::to_string(e.line);
    const model::ParamSpec* spec = model::find_param(e.key);
    if (!spec) throw InputError(at + ": unknown key '" + shown(e.key) + "'");
    spec->set(p, model::parse_value(*spec, e.value, at));
  }
}

void apply_override(model::Params& p, const std::string& assignment, const std::string& where) {
  const auto eq = assignment.find('=');
  if (eq == std::string::npos)
    throw InputError(where + ": expected key=value, got '" + shown(assignment) + "'");
  const std::string key = trim(assignment.substr(0, eq));
  const model::ParamSpec* spec = model::find_param(key);
  if (!spec) throw InputError(where + ": unknown key '" + shown(key) + "' (see `revreplay params`)");
  spec->set(p, model::parse_value(*spec, assignment.substr(eq + 1), where));
}

ResolvedConfig resolve(const std::string& preset, const std::vector<std::string>& overrides, bool validate) {
  ResolvedConfig rc;
  rc.preset = preset;
  rc.params = model::default_params();
  std::string text = embedded_preset(preset);
  std::string where = "models/" + preset + ".ini";
  if (text.empty()) {
    std::error_code ec;
    if (!std::filesystem::exists(preset, ec)) {
      std::string names;
      for (const auto& n : preset_names()) names += (names.empty() ? "" : "|") + n;
      throw InputError("--preset '" + shown(preset, 200) + "' is neither a built-in preset (" + names + ") nor a readable file");
    }
    text = read_file(preset, "--preset");
    where = preset;
  }
  apply_ini(rc.params, text, where);
  for (const auto& o : overrides) {
    apply_override(rc.params, o, "override '" + o + "'");
    const auto eq = o.find('=');
    rc.overrides.emplace_back(trim(o.substr(0, eq)), trim(o.substr(eq + 1)));
  }
  if (validate) model::validate(rc.params);
  return rc;
}

std::string to_ini(const model::Params& p) {
  std::ostringstream os;
  std::string section;
  for (const auto& s : model::param_table()) {
    const auto dot = s.key.find('.');
    const std::string sec = s.key.substr(0, dot);
    if (sec != section) {
      os << (section.empty() ? "" : "\n") << "[" << sec << "]\n";
      section = sec;
    }
    os << s.key.substr(dot + 1) << " = " << model::format_value(s, p) << "\n";
  }
  return os.str();
}

}  // namespace revreplay::io
