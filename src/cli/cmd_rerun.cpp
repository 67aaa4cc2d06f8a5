// revreplay rerun: repeat a run from its manifest.json into a new directory. The manifest holds
// the exact argv and working directory, and the SHA-256 of every input file; those are checked
// before anything runs, and the same binary and libraries then give byte-identical results
// (docs/cli.md: limits of the guarantee).
#include <unistd.h>

#include <filesystem>
#include <iostream>
#include <nlohmann/json.hpp>
#include <set>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "io/config.hpp"
#include "io/integrity.hpp"
#include "io/manifest.hpp"
#include "version.hpp"

namespace revreplay::cli {
namespace {

using nlohmann::json;

// A manifest's string, or throw naming the key.
std::string string_at(const json& m, const std::string& key, const std::string& where) {
  const auto it = m.find(key);
  if (it == m.end() || !it->is_string()) throw InputError(where + ": \"" + key + "\" is missing or not a string");
  return it->get<std::string>();
}

// path/digest pairs of one input entry: "key": "path" + "key_sha256": "hex", or arrays of both.
void collect(const json& obj, const std::string& key, const std::string& where,
             std::vector<std::pair<std::string, std::string>>& out) {
  const json& sums = obj.at(key + "_sha256");
  const auto files = obj.find(key);
  if (files == obj.end()) throw InputError(where + ": \"" + key + "_sha256\" without \"" + key + "\"");
  if (sums.is_string() && files->is_string()) {
    out.emplace_back(files->get<std::string>(), sums.get<std::string>());
    return;
  }
  if (!sums.is_array() || !files->is_array() || sums.size() != files->size())
    throw InputError(where + ": \"" + key + "\" and \"" + key + "_sha256\" do not match (one path per digest)");
  for (std::size_t i = 0; i < sums.size(); ++i) {
    if (!sums[i].is_string() || !(*files)[i].is_string())
      throw InputError(where + ": \"" + key + "\"[" + std::to_string(i) + "] is not a string");
    out.emplace_back((*files)[i].get<std::string>(), sums[i].get<std::string>());
  }
}

}  // namespace

std::vector<std::string> argv_list(int argc, char** argv) {
  std::vector<std::string> v{"revreplay"};
  for (int i = 0; i < argc; ++i) v.emplace_back(argv[i]);
  return v;
}

std::string current_dir() {
  std::error_code ec;
  return std::filesystem::current_path(ec).string();
}

RerunManifest parse_rerun_manifest(const std::string& text, const std::string& where) {
  json m;
  try {
    m = json::parse(text);
  } catch (const json::exception& e) {  // a syntax error, or a number out of range (1e400)
    throw InputError(where + ": not valid JSON (" + std::string(e.what()) + ")");
  }
  if (!m.is_object()) throw InputError(where + ": not a JSON object (not a revreplay manifest)");
  if (!m.contains("argv") || !m["argv"].is_array()) throw InputError(where + ": no \"argv\" (written by an older revreplay?)");
  RerunManifest out;
  for (const json& a : m["argv"]) {
    if (!a.is_string()) throw InputError(where + ": \"argv\" holds a non-string");
    out.argv.push_back(a.get<std::string>());
  }
  // What is executed is the command as it was parsed (full option names), not as it was typed.
  if (m.contains("normalised_argv")) {
    if (!m["normalised_argv"].is_array()) throw InputError(where + ": \"normalised_argv\" is not an array");
    std::vector<std::string> norm;
    for (const json& a : m["normalised_argv"]) {
      if (!a.is_string()) throw InputError(where + ": \"normalised_argv\" holds a non-string");
      norm.push_back(a.get<std::string>());
    }
    if (norm.size() < 2 || out.argv.size() < 2 || norm[1] != out.argv[1])
      throw InputError(where + ": \"normalised_argv\" and \"argv\" name different commands");
    out.argv = norm;
  }
  if (m.contains("build") && m["build"].is_object()) {
    out.version = m["build"].value("version", std::string());
    out.git_revision = m["build"].value("git_revision", std::string());
  }
  // Only the commands that write a manifest can be repeated; a manifest naming `rerun` (or
  // anything else) would otherwise make rerun call itself, or run what no run wrote.
  static const std::set<std::string> repeatable = {"run", "sweep", "merge", "trace", "accuracy", "replay-analysis"};
  if (out.argv.size() < 2 || !repeatable.count(out.argv[1]))
    throw InputError(where + ": \"argv\" names " +
                     (out.argv.size() < 2 ? std::string("no command") : "'" + io::shown(out.argv[1]) + "'") +
                     "; rerun repeats run, sweep, merge, trace, accuracy or replay-analysis");
  if (m.contains("cwd")) out.cwd = string_at(m, "cwd", where);
  // Every input with its digest: "key" + "key_sha256" in "inputs" (strings or arrays).
  if (m.contains("inputs")) {
    const json& in = m["inputs"];
    if (!in.is_object()) throw InputError(where + ": \"inputs\" is not an object");
    const std::string suffix = "_sha256";
    for (const auto& item : in.items()) {
      const std::string& key = item.key();
      if (key.size() > suffix.size() && key.compare(key.size() - suffix.size(), suffix.size(), suffix) == 0)
        collect(in, key.substr(0, key.size() - suffix.size()), where + " inputs", out.inputs);
    }
  }
  return out;
}

int cmd_rerun(int argc, char** argv) {
  po::options_description desc("rerun options");
  desc.add_options()
      ("manifest", po::value<std::string>(), "manifest.json of the run to repeat")
      ("out", po::value<std::string>(), "new output directory (must be absent or empty, unless --force)")
      ("force", "replace the contents of a non-empty --out");
  po::variables_map vm;
  if (!parse(argc, argv, desc, vm, "usage: revreplay rerun --manifest DIR/manifest.json --out NEW_DIR")) return 0;
  if (!vm.count("manifest") || !vm.count("out")) throw InputError("--manifest and --out are required (see --help)");
  const std::string where = vm["manifest"].as<std::string>();
  const std::string text = io::read_file(where, "--manifest");
  const RerunManifest m = parse_rerun_manifest(text, where);
  io::check_seal(text, where);  // a manifest edited since it was written is not repeated
  const std::vector<std::string>& args = m.argv;
  const std::string& cwd = m.cwd;
  const auto& files = m.inputs;
  for (const auto& [file, sum] : files) {
    std::string path = file;
    if (!cwd.empty() && !path.empty() && path.front() != '/') path = cwd + "/" + path;
    const std::string now = io::file_sha256(path, "rerun input");
    if (now != sum)
      throw InputError("rerun: input '" + io::shown(path, 200) + "' has changed since the run (sha256 " + sum.substr(0, 16) +
                       "... then, " + now.substr(0, 16) + "... now)");
  }
  if (m.version != kVersion || m.git_revision != kGitRevision)
    std::cerr << "rerun: note: the manifest was written by revreplay " << io::shown(m.version) << " ("
              << io::shown(m.git_revision) << "), this is " << kVersion << " (" << kGitRevision
              << "); the results may differ (docs/cli.md, rerun)\n";
  const std::string out = std::filesystem::absolute(vm["out"].as<std::string>()).string();
  std::vector<std::string> next;
  for (std::size_t k = 1; k < args.size(); ++k) {
    // The new directory's ownership is decided here, not by the old run's flags (the normalised
    // argv spells every option out: `--out=DIR`, `--force`, `--resume`).
    if (args[k] == "--resume" || args[k] == "--force" || args[k].rfind("--out=", 0) == 0) continue;
    next.push_back(args[k]);
  }
  next.push_back("--out=" + out);
  if (vm.count("force")) next.push_back("--force");
  if (!cwd.empty() && chdir(cwd.c_str()) != 0) throw InputError("rerun: cannot enter the run's directory '" + cwd + "'");
  std::vector<char*> cargv;
  std::string self = "revreplay";
  cargv.push_back(self.data());
  for (auto& a : next) cargv.push_back(a.data());
  cargv.push_back(nullptr);
  std::cerr << "rerun:";
  for (const auto& a : next) std::cerr << " " << a;
  std::cerr << "\n";
  execv("/proc/self/exe", cargv.data());
  throw std::runtime_error("rerun: cannot execute /proc/self/exe");
}

}  // namespace revreplay::cli
