// revreplay run: the closed-loop task, many experiments of one condition (experiment/runner.hpp).
#include <chrono>
#include <csignal>
#include <iostream>

#include "cli/common.hpp"
#include "cli/run.hpp"
#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "experiment/arguments.hpp"
#include "experiment/runner.hpp"
#include "io/manifest.hpp"
#include "sim/preflight.hpp"

namespace revreplay::cli {
namespace {

constexpr const char* kUsage =
    "usage: revreplay run --out DIR [--preset reference|paper] [--replay on|off] [--tau-e S] [--eta X]\n"
    "                     [--trials 20] [--experiments 40] [--seed N] [--threads N]\n"
    "                     [--body ode|kinematic] [--integrator cvode|euler] [--record-trajectory]\n"
    "                     [--record-weights] [--record-activity [--activity-dt 0.01] [--format csv|hdf5]]\n"
    "                     [--resume | --force] [--set key=value ...]\n"
    "\n"
    "Runs independent experiments (new random weights each) of the water-maze task and writes\n"
    "DIR/trials.csv (one row per trial) and DIR/manifest.json. Results do not depend on --threads.\n"
    "A non-empty DIR is refused unless --resume (its finished experiments are checked to be of this\n"
    "configuration and kept) or --force (it is replaced).";

}  // namespace

po::options_description run_options() {
  po::options_description desc("run options");
  desc.add_options()
      ("out", po::value<std::string>(), "output directory")
      ("trials", po::value<int>()->default_value(20), "trials per experiment")
      ("experiments", po::value<int>()->default_value(40), "independent experiments")
      ("seed", po::value<std::string>()->default_value("1"), "seed of every random stream")
      (experiment::kBodyShortcut.option, po::value<std::string>(), experiment::kBodyShortcut.help)
      ("record-trajectory", "write every pose (10 ms) and event to DIR/trajectories/")
      ("record-weights", "write the weights at the start and after every trial to DIR/weights/")
      ("record-activity", "write pose, place-cell rates, action population vector and events, every phase, to DIR/activity/")
      ("activity-dt", po::value<double>(), "activity sample interval in seconds of the experiment clock (default 0.01)")
      ("format", po::value<std::string>(), "activity file format: csv (default) or hdf5")
      ("quiet", "no progress line");
  add_threads_option(desc);
  add_output_options(desc, true);
  add_model_options(desc);
  return desc;
}

// The model options, with --body as the shortcut of --set body.model=...
io::ResolvedConfig resolve_run_model(const po::variables_map& vm) {
  if (!vm.count("body")) return resolve_model(vm);
  po::variables_map vm2 = vm;
  std::vector<std::string> sets = vm.count("set") ? vm["set"].as<std::vector<std::string>>() : std::vector<std::string>{};
  sets.push_back(std::string(experiment::kBodyShortcut.key) + "=" + vm["body"].as<std::string>());
  vm2.erase("set");
  vm2.insert({"set", po::variable_value(sets, false)});
  return resolve_model(vm2);
}

// --record-activity with its --activity-dt and --format (refused without it).
void activity_options(const po::variables_map& vm, experiment::RunSpec& spec) {
  spec.record_activity = vm.count("record-activity") > 0;
  if (!spec.record_activity && (vm.count("activity-dt") || vm.count("format")))
    throw InputError(std::string(vm.count("format") ? "--format" : "--activity-dt") + " applies to --record-activity, which is not given");
  if (vm.count("activity-dt")) {
    spec.activity_dt = vm["activity-dt"].as<double>();
    experiment::check(experiment::kActivityDtRange, spec.activity_dt, "--activity-dt");
  }
  if (vm.count("format")) {
    const std::string f = vm["format"].as<std::string>();
    if (f == "csv") spec.activity_format = experiment::ActivityFormat::csv;
    else if (f == "hdf5") spec.activity_format = experiment::ActivityFormat::hdf5;
    else throw InputError("--format '" + io::shown(f) + "' is not one of csv|hdf5");
  }
}

experiment::RunSpec run_spec(const po::variables_map& vm, const io::ResolvedConfig& rc, const ThreadCount& threads) {
  experiment::RunSpec spec;
  spec.params = rc.params;
  spec.trials = vm["trials"].as<int>();
  spec.experiments = vm["experiments"].as<int>();
  spec.seed = seed_option(vm);
  spec.threads = threads.n;
  spec.out = vm["out"].as<std::string>();
  spec.record_trajectory = vm.count("record-trajectory") > 0;
  spec.record_weights = vm.count("record-weights") > 0;
  activity_options(vm, spec);
  spec.resume = vm.count("resume") > 0;
  spec.quiet = vm.count("quiet") > 0;
  spec.label = "run: ";
  experiment::check(experiment::kTrialsRange, spec.trials, "--trials");
  experiment::check(experiment::kExperimentsRange, spec.experiments, "--experiments");
  return spec;
}

// The HDF5 activity files carry what the manifest will say.
std::string activity_attributes(int argc, char** argv, const io::ResolvedConfig& rc, const experiment::RunSpec& spec) {
  io::Json a;
  a.str("tool", "revreplay").str("command_line", command_line(argc, argv)).raw("build", io::build_info_json())
      .str("preset", rc.preset).integer("seed", static_cast<long long>(spec.seed))
      .num("activity_dt", spec.activity_dt).raw("config", io::params_json(rc.params));
  return a.dump();
}

std::string run_manifest(const RunManifest& r, const experiment::RunOutcome& o) {
  const experiment::RunSpec& spec = r.spec;
  io::Json overrides;
  for (const auto& [k, v] : r.rc.overrides) overrides.str(k, v);
  io::Json run;
  run.integer("experiments", spec.experiments)
      .integer("trials", spec.trials)
      .integer("threads", spec.threads)
      .str("threads_from", r.threads.source)
      .integer("completed", o.completed)
      .integer("resumed", o.resumed)
      .integer("failed", long(o.failures.size()))
      .boolean("interrupted", o.interrupted)
      .boolean("record_trajectory", spec.record_trajectory)
      .boolean("record_weights", spec.record_weights)
      .boolean("record_activity", spec.record_activity)
      .num("wall_seconds", o.wall_seconds)
      .num("simulated_seconds", o.simulated_seconds)
      .num("real_time_factor_per_thread",
           o.wall_seconds > 0 ? o.simulated_seconds / o.wall_seconds / std::min(spec.threads, std::max(1, spec.experiments)) : 0);
  if (!r.extra_key.empty()) run.raw(r.extra_key, r.extra_json);
  io::Json m = manifest_head(r.command, r.argc, r.argv, r.started);
  m.str("preset", r.rc.preset)
      .raw("overrides", overrides.dump())
      .integer("seed", static_cast<long long>(spec.seed))
      .raw("inputs", r.inputs.dump())
      .str("config_sha256", experiment::run_provenance(spec).digest)
      .raw("config", io::params_json(r.rc.params))
      .raw("run", run.dump())
      .strings("files", spec.record_activity ? std::vector<std::string>{"trials.csv", "parts/", "provenance.json", "activity/"}
                                             : std::vector<std::string>{"trials.csv", "parts/", "provenance.json"});
  return io::seal(m.dump());
}

void print_outcome(const experiment::RunSpec& spec, const experiment::RunOutcome& o, const char* command) {
  std::cerr << command << ": " << o.completed << "/" << spec.experiments << " experiments (" << o.resumed << " resumed), "
            << o.simulated_seconds << " s simulated in " << o.wall_seconds << " s";
  if (!o.failures.empty()) std::cerr << ", " << o.failures.size() << " failed (failures.csv)";
  if (o.interrupted) std::cerr << ", interrupted";
  std::cerr << ", wrote " << spec.out << "\n";
}

int cmd_run(int argc, char** argv) {
  po::options_description desc = run_options();
  po::variables_map vm;
  if (!parse(argc, argv, desc, vm, kUsage)) return 0;
  if (!vm.count("out")) throw InputError("--out is required (see --help)");
  const io::ResolvedConfig rc = resolve_run_model(vm);
  const ThreadCount threads = threads_option(vm);
  experiment::RunSpec spec = run_spec(vm, rc, threads);
  io::Json inputs;
  add_model_input_digests(vm, inputs);
  if (spec.record_activity) spec.activity_attrs = activity_attributes(argc, argv, rc, spec);
  sim::preflight(rc.params);  // the body and the start pose, before anything is written
  const std::unique_ptr<io::OutputDir> dir = claim_output(vm, {"run", model_input_paths(vm), false, true});
  dir->keep_on_failure();  // finished experiments stay for --resume

  const std::atomic<bool>& stop = interrupt_flag();
  const std::string started = io::now_utc();
  experiment::RunOutcome o = experiment::run_experiments(spec, stop);
  const RunManifest what{argc, argv, rc, spec, threads, inputs, started, "run", "", ""};
  if (!o.interrupted) {
    // trials.csv and the manifest come together, or (a signal first) not at all.
    io::PendingFiles files;
    experiment::write_trials(files, spec.out, o);
    files.write(spec.out + "/manifest.json", run_manifest(what, o));
    if (interrupt::commit()) {
      files.commit();
      print_outcome(spec, o, "run");
      dir->commit();
      return o.failures.empty() ? 0 : 3;
    }
    o.interrupted = true;
  }
  io::PendingFiles files;
  experiment::write_trials(files, spec.out, o);
  files.write(spec.out + "/manifest.json", run_manifest(what, o));
  files.commit();
  print_outcome(spec, o, "run");
  return interrupt::exit_code();
}

}  // namespace revreplay::cli
