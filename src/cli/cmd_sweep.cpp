// revreplay sweep / merge: grids of conditions x experiments (experiment/sweep.hpp).
#include <algorithm>
#include <csignal>
#include <filesystem>
#include <iostream>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "experiment/runner.hpp"
#include "experiment/sweep.hpp"
#include "io/config.hpp"
#include "io/integrity.hpp"
#include "io/manifest.hpp"

namespace revreplay::cli {
namespace {

constexpr const char* kSweepUsage =
    "usage: revreplay sweep --config experiments/<name>.ini --out DIR [--threads N]\n"
    "                       [--shard K/N] [--resume | --force] [--dry-run]\n"
    "\n"
    "Runs every (condition, experiment) of a sweep file; writes DIR/<condition>/trials.csv,\n"
    "DIR/trials_all.csv, DIR/summary.csv and DIR/manifest.json.";

constexpr const char* kMergeUsage =
    "usage: revreplay merge --config experiments/<name>.ini [--set ...] --out DIR [--force] SHARD_DIR...\n"
    "\n"
    "Combines the shard directories of one sweep into DIR (the same files a single run writes).";

std::string manifest(const experiment::SweepConfig& cfg, const std::string& command_line,
                     const std::vector<std::string>& argv, const std::string& started,
                     const experiment::SweepOutcome* o, const std::string& shard, const ThreadCount& threads) {
  io::Json conds;
  for (const auto& c : cfg.conditions) {
    io::Json j;
    j.str("preset", c.preset);
    io::Json s;
    for (const auto& [k, v] : c.settings) s.str(k, v);
    j.raw("settings", s.dump()).raw("config", io::params_json(c.params));
    conds.raw(c.name, j.dump());
  }
  io::Json run;
  if (o) {
    run.integer("items", o->items)
        .integer("done", o->done)
        .integer("resumed", o->resumed)
        .integer("failed", o->failed)
        .boolean("interrupted", o->interrupted)
        .num("wall_seconds", o->wall_seconds)
        .num("simulated_seconds", o->simulated_seconds)
        .integer("threads", threads.n)
        .str("threads_from", threads.source)
        .str("shard", shard);
  }
  // Every input file: the sweep file, and the presets it names that are files.
  io::Json inputs;
  inputs.str("sweep_file", cfg.path).str("sweep_file_sha256", io::file_sha256(cfg.path, "sweep config"));
  std::vector<std::string> preset_files, preset_sums;
  for (const auto& c : cfg.conditions)
    if (io::embedded_preset(c.preset).empty() &&
        std::find(preset_files.begin(), preset_files.end(), c.preset) == preset_files.end()) {
      preset_files.push_back(c.preset);
      preset_sums.push_back(io::file_sha256(c.preset, "sweep preset"));
    }
  if (!preset_files.empty()) inputs.strings("presets", preset_files).strings("presets_sha256", preset_sums);
  io::Json m;
  m.str("tool", "revreplay")
      .str("command", o ? "sweep" : "merge")
      .str("command_line", command_line)
      .strings("argv", argv)
      .strings("normalised_argv", normalised_argv())
      .str("cwd", current_dir())
      .str("started_at", started)
      .raw("build", io::build_info_json())
      .raw("inputs", inputs.dump())
      .str("name", cfg.name)
      .integer("experiments", cfg.experiments)
      .integer("trials", cfg.trials)
      .integer("seed", static_cast<long long>(cfg.seed))
      .boolean("paired", cfg.paired)
      .raw("conditions", conds.dump())
      .raw("run", run.dump());
  return io::seal(m.dump());
}

// The files a sweep reads: the sweep file and the presets it names that are files.
std::vector<std::string> input_paths(const experiment::SweepConfig& cfg) {
  std::vector<std::string> v{cfg.path};
  for (const auto& c : cfg.conditions)
    if (io::embedded_preset(c.preset).empty()) v.push_back(c.preset);
  return v;
}

}  // namespace

int cmd_sweep(int argc, char** argv) {
  po::options_description desc("sweep options");
  desc.add_options()
      ("config", po::value<std::string>(), "sweep file (experiments/*.ini)")
      ("out", po::value<std::string>(), "output directory")
      ("shard", po::value<std::string>()->default_value("1/1"), "run the K-th of N disjoint slices (K/N)")
      ("set", po::value<std::vector<std::string>>()->composing(), "override a parameter in every condition (key=value)")
      ("dry-run", "list the conditions and the work, run nothing")
      ("quiet", "no progress line");
  add_threads_option(desc);
  add_output_options(desc, true);
  po::variables_map vm;
  if (!parse(argc, argv, desc, vm, kSweepUsage)) return 0;
  if (!vm.count("config")) throw InputError("--config is required (see --help)");
  const std::vector<std::string> sets = vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  const experiment::SweepConfig cfg = experiment::read_sweep(vm["config"].as<std::string>(), sets);
  const experiment::Shard shard = experiment::parse_shard(vm["shard"].as<std::string>());
  const ThreadCount tc = threads_option(vm);
  const int threads = tc.n;
  if (vm.count("dry-run")) {
    std::cout << cfg.conditions.size() << " conditions x " << cfg.experiments << " experiments x " << cfg.trials
              << " trials (shard " << shard.k << "/" << shard.n << ")\n";
    for (const auto& c : cfg.conditions) std::cout << "  " << c.name << "\n";
    return 0;
  }
  if (!vm.count("out")) throw InputError("--out is required (see --help)");
  const std::string out = vm["out"].as<std::string>();
  const std::unique_ptr<io::OutputDir> dir = claim_output(vm, {"sweep", input_paths(cfg), false, true});
  dir->keep_on_failure();  // finished items stay for --resume
  const std::atomic<bool>& stop = interrupt_flag();
  const std::string started = io::now_utc();
  experiment::SweepOutcome o = experiment::run_sweep(cfg, out, threads, shard, vm.count("resume") > 0,
                                                     vm.count("quiet") > 0, stop);
  const std::string mpath = out + (shard.n == 1 ? "/manifest.json" : "/manifest_shard" + std::to_string(shard.k) + ".json");
  auto write_outputs = [&](io::PendingFiles& files) {
    if (shard.n == 1) experiment::assemble(cfg, out, files);
    files.write(mpath, manifest(cfg, command_line(argc, argv), argv_list(argc, argv), started, &o, vm["shard"].as<std::string>(), tc));
  };
  auto report = [&] {
    std::cerr << "sweep: " << o.done << "/" << o.items << " items (" << o.resumed << " resumed, " << o.failed
              << " failed) in " << o.wall_seconds << " s, " << o.simulated_seconds << " s simulated";
    if (o.interrupted) std::cerr << ", interrupted";
    std::cerr << ", wrote " << out << "\n";
  };
  if (!o.interrupted) {
    // The assembled tables and the manifest come together, or (a signal first) not at all.
    io::PendingFiles files;
    write_outputs(files);
    if (interrupt::commit()) {
      files.commit();
      report();
      dir->commit();
      return o.failed ? 3 : 0;
    }
    o.interrupted = true;
  }
  io::PendingFiles files;
  write_outputs(files);
  files.commit();
  report();
  return interrupt::exit_code();
}

int cmd_merge(int argc, char** argv) {
  po::options_description desc("merge options");
  desc.add_options()
      ("config", po::value<std::string>(), "the sweep file the shards ran")
      ("set", po::value<std::vector<std::string>>()->composing(), "the --set overrides the shards ran with")
      ("out", po::value<std::string>(), "output directory")
      ("shards", po::value<std::vector<std::string>>(), "shard directories");
  add_output_options(desc, false);
  po::positional_options_description pos;
  pos.add("shards", -1);
  po::variables_map vm;
  if (!parse(argc, argv, desc, vm, kMergeUsage, &pos)) return 0;
  if (!vm.count("config")) throw InputError("--config is required (see --help)");
  if (!vm.count("out")) throw InputError("--out is required (see --help)");
  if (!vm.count("shards")) throw InputError("merge: give at least one shard directory");
  const std::vector<std::string> sets = vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  const experiment::SweepConfig cfg = experiment::read_sweep(vm["config"].as<std::string>(), sets);
  const std::vector<std::string> shards = vm["shards"].as<std::vector<std::string>>();
  // Everything is checked (every shard, every part) before --out is claimed, let alone replaced.
  const experiment::MergePlan plan = experiment::plan_merge(cfg, shards);
  std::vector<std::string> inputs = input_paths(cfg);
  inputs.insert(inputs.end(), shards.begin(), shards.end());
  const std::unique_ptr<io::OutputDir> dir = claim_output(vm, {"merge", inputs, true, false});
  const std::string started = io::now_utc();
  io::PendingFiles files;
  const int n = experiment::apply_merge(cfg, plan, dir->out(), files, interrupt_flag());
  files.write(dir->out() + "/manifest.json",
              manifest(cfg, command_line(argc, argv), argv_list(argc, argv), started, nullptr, "", ThreadCount{}));
  files.commit();
  dir->commit();  // the commit point: the old contents or these, never a mixture
  const int total = int(cfg.conditions.size()) * cfg.experiments;
  std::cerr << "merge: " << n << "/" << total << " items complete, wrote " << dir->path() << "\n";
  return n == total ? 0 : 4;
}

}  // namespace revreplay::cli
