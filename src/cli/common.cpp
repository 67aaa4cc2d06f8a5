#include "cli/common.hpp"

#include <sched.h>

#include <charconv>
#include <cstdlib>
#include <cmath>
#include <csignal>
#include <cstdio>
#include <filesystem>
#include <iostream>

#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "experiment/arguments.hpp"
#include "experiment/runner.hpp"
#include "io/integrity.hpp"

namespace revreplay::cli {

using experiment::kShortcuts;  // the named parameter shortcuts: experiment/arguments.hpp

std::string data_file(const std::string& relative) {
  namespace fs = std::filesystem;
  std::vector<fs::path> roots;
  if (const char* env = std::getenv("REVREPLAY_DATA"); env && *env) roots.emplace_back(env);
  std::error_code ec;
  const fs::path exe = fs::read_symlink("/proc/self/exe", ec);
  if (!ec) roots.push_back(exe.parent_path().parent_path() / "share" / "revreplay");
  roots.emplace_back(REVREPLAY_SOURCE_DIR);
  std::string tried;
  for (const fs::path& r : roots) {
    const fs::path p = r / relative;
    if (fs::is_regular_file(p, ec)) return p.string();
    tried += (tried.empty() ? "" : ", ") + p.string();
  }
  throw InputError("cannot find revreplay's " + relative + " (looked in " + tried +
                   "); set REVREPLAY_DATA to the installed share/revreplay, or name the file explicitly");
}

void add_threads_option(po::options_description& desc) {
  // (The default is not computed here: a bad SLURM_CPUS_PER_TASK must not block an explicit --threads.)
  desc.add_options()("threads", po::value<int>(),
                     "worker threads (default: the CPUs this process may use, capped by SLURM_CPUS_PER_TASK)");
}

std::uint64_t seed_option(const po::variables_map& vm) {
  const std::string text = vm["seed"].as<std::string>();
  std::uint64_t v = 0;
  const auto [p, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (text.empty() || ec != std::errc() || p != text.data() + text.size() || v > experiment::kSeedRange.hi)
    throw InputError("--seed '" + io::shown(text) + "' must be a whole number in [0, " +
                     std::to_string(experiment::kSeedRange.hi) + "]");
  return v;
}

ThreadCount threads_option(const po::variables_map& vm) {
  if (!vm.count("threads")) return default_threads();
  const int n = vm["threads"].as<int>();
  experiment::check(experiment::kThreadsRange, n, "--threads");
  return {n, "--threads"};
}

void add_model_options(po::options_description& desc) {
  desc.add_options()
      ("preset", po::value<std::string>()->default_value("reference"), "model preset: reference|paper or an .ini path")
      ("config", po::value<std::vector<std::string>>()->composing(), "extra .ini file(s) applied after the preset")
      ("set", po::value<std::vector<std::string>>()->composing(), "override a parameter: --set key=value (repeatable; see `revreplay params`)");
  for (const auto& s : kShortcuts) desc.add_options()(s.option, po::value<std::string>(), s.help);
}

io::ResolvedConfig resolve_model(const po::variables_map& vm) {
  std::vector<std::string> overrides, sources;
  if (vm.count("set"))
    for (const auto& o : vm["set"].as<std::vector<std::string>>()) {
      overrides.push_back(o);
      sources.push_back("--set '" + io::shown(o) + "'");
    }
  for (const auto& s : kShortcuts)
    if (vm.count(s.option)) {
      std::string v = vm[s.option].as<std::string>();
      overrides.push_back(std::string(s.key) + "=" + v);
      sources.push_back("--" + std::string(s.option) + " '" + io::shown(v) + "'");
    }
  // One key given twice - in two --config files, a file and the command line, or twice on the
  // command line - would silently keep the last: refuse. (The preset is the base they override.)
  std::vector<std::pair<std::string, std::string>> given;  // key, where
  std::vector<std::pair<std::string, std::string>> files;  // path, text
  if (vm.count("config"))
    for (const auto& path : vm["config"].as<std::vector<std::string>>()) {
      files.emplace_back(path, io::read_file(path, "--config file"));
      for (const io::IniEntry& e : io::parse_ini(files.back().second, path))
        given.emplace_back(e.key, path + ":" + std::to_string(e.line));
    }
  for (std::size_t i = 0; i < overrides.size(); ++i)
    given.emplace_back(io::trim_copy(overrides[i].substr(0, overrides[i].find('='))), sources[i]);
  for (std::size_t i = 0; i < given.size(); ++i)
    for (std::size_t j = 0; j < i; ++j)
      if (given[i].first == given[j].first)
        throw InputError(given[j].second + " and " + given[i].second + " both set '" + io::shown(given[i].first) +
                         "'; give it once");
  io::ResolvedConfig rc = io::resolve(vm["preset"].as<std::string>(), {}, false);
  for (const auto& [path, text] : files) {
    io::apply_ini(rc.params, text, path);
    rc.overrides.emplace_back("config", path);
  }
  for (const auto& o : overrides) {
    io::apply_override(rc.params, o, "override '" + o + "'");
    const auto eq = o.find('=');
    rc.overrides.emplace_back(o.substr(0, eq), o.substr(eq + 1));
  }
  model::validate(rc.params);
  return rc;
}

namespace {
std::vector<std::string> g_normalised;  // the command as parsed (one command per process)
}

bool parse(int argc, char** argv, const po::options_description& desc, po::variables_map& vm, const char* usage,
           const po::positional_options_description* pos) {
  po::options_description all(desc);
  all.add_options()("help,h", "show this help");
  try {
    po::command_line_parser parser(argc, argv);
    // Options are spelt out: Boost would take `--forc` for `--force` (and rerun repeats argv).
    parser.options(all).style(po::command_line_style::default_style & ~po::command_line_style::allow_guessing);
    if (pos) parser.positional(*pos);
    const po::parsed_options parsed = parser.run();
    po::store(parsed, vm);
    po::notify(vm);
    // The normalised command: every option by its full name, `--name=value` (a value that starts
    // with '-' stays a value), in the order given; positional arguments last.
    std::vector<std::string> norm{"revreplay", argc > 0 ? argv[0] : ""}, positional;
    for (const po::option& o : parsed.options) {
      if (o.string_key == "help") continue;
      if (o.position_key >= 0) {
        positional.insert(positional.end(), o.value.begin(), o.value.end());
        continue;
      }
      if (o.value.empty()) norm.push_back("--" + o.string_key);
      for (const std::string& v : o.value) norm.push_back("--" + o.string_key + "=" + v);
    }
    norm.insert(norm.end(), positional.begin(), positional.end());
    g_normalised = norm;
  } catch (const po::error& e) {
    throw InputError(std::string(e.what()) + " (see --help)");
  }
  if (vm.count("help")) {
    std::cout << usage << "\n\n" << all << "\n";
    return false;
  }
  return true;
}

const std::vector<std::string>& normalised_argv() { return g_normalised; }

std::string command_line(int argc, char** argv) {
  std::string s = "revreplay";
  for (int i = 0; i < argc; ++i) s += std::string(" ") + argv[i];
  return s;
}

void add_output_options(po::options_description& desc, bool resumable) {
  desc.add_options()("force", "replace the contents of a non-empty --out directory");
  if (resumable) desc.add_options()("resume", "continue the run in --out (its finished parts are checked and kept)");
}

std::unique_ptr<io::OutputDir> claim_output(const po::variables_map& vm, io::OutputClaim claim) {
  if (!vm.count("out")) throw InputError("--out is required (see --help)");
  const bool resume = claim.resumable && vm.count("resume");
  const bool force = vm.count("force") > 0;
  if (resume && force) throw InputError("--resume and --force exclude each other (keep the run, or replace it)");
  const io::OutputDir::Mode mode = resume ? io::OutputDir::Mode::resume
                                          : (force ? io::OutputDir::Mode::force : io::OutputDir::Mode::fresh);
  interrupt::throw_if_set();  // a signal during the checks: nothing was changed
  return std::make_unique<io::OutputDir>(vm["out"].as<std::string>(), mode, std::move(claim));
}

const std::atomic<bool>& interrupt_flag() { return interrupt::flag(); }

void throw_if_interrupted() { interrupt::throw_if_set(); }

void add_model_input_digests(const po::variables_map& vm, io::Json& inputs) {
  const std::string preset = vm["preset"].as<std::string>();
  if (io::embedded_preset(preset).empty()) inputs.str("preset", preset).str("preset_sha256", io::file_sha256(preset, "--preset"));
  if (vm.count("config")) {
    std::vector<std::string> files = vm["config"].as<std::vector<std::string>>();
    std::vector<std::string> sums;
    for (const auto& f : files) sums.push_back(io::file_sha256(f, "--config file"));
    inputs.strings("config", files).strings("config_sha256", sums);
  }
}

std::vector<std::string> model_input_paths(const po::variables_map& vm) {
  std::vector<std::string> out;
  const std::string preset = vm["preset"].as<std::string>();
  if (io::embedded_preset(preset).empty()) out.push_back(preset);
  if (vm.count("config"))
    for (const auto& f : vm["config"].as<std::vector<std::string>>()) out.push_back(f);
  return out;
}

std::vector<double> parse_number_list(const std::string& text, const std::string& option,
                                      std::vector<std::string>* tokens) {
  std::vector<double> out;
  std::size_t start = 0;
  while (start <= text.size()) {
    std::size_t end = text.find(',', start);
    if (end == std::string::npos) end = text.size();
    std::string tok = text.substr(start, end - start);
    const auto b = tok.find_first_not_of(" \t");
    const auto e = tok.find_last_not_of(" \t");
    tok = b == std::string::npos ? "" : tok.substr(b, e - b + 1);
    double v = 0;
    const auto [p, ec] = std::from_chars(tok.data(), tok.data() + tok.size(), v);
    if (tok.empty() || ec != std::errc() || p != tok.data() + tok.size() || !std::isfinite(v))
      throw InputError("--" + option + " value '" + io::shown(tok) + "' is not a finite number");
    for (std::size_t k = 0; k < out.size(); ++k)
      if (out[k] == v)
        throw InputError("--" + option + " lists " + tok + " twice (entries " + std::to_string(k + 1) + " and " +
                         std::to_string(out.size() + 1) + ")");
    out.push_back(v);
    if (tokens) tokens->push_back(tok);
    start = end + 1;
  }
  return out;
}

io::Json manifest_head(const std::string& command, int argc, char** argv, const std::string& started) {
  io::Json m;
  m.str("tool", "revreplay")
      .str("command", command)
      .str("command_line", command_line(argc, argv))
      .strings("argv", argv_list(argc, argv))
      .strings("normalised_argv", normalised_argv())
      .str("cwd", current_dir());
  if (!started.empty()) m.str("started_at", started);
  m.raw("build", io::build_info_json());
  return m;
}

}  // namespace revreplay::cli
