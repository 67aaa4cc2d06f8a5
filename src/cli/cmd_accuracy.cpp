// revreplay accuracy: integration error of CVODE and fixed-step Euler against a converged
// reference on a prescribed trajectory (experiment/accuracy.hpp).
#include <cmath>
#include <iostream>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "common/number.hpp"
#include "experiment/accuracy.hpp"
#include "io/csv.hpp"
#include "io/manifest.hpp"

namespace revreplay::cli {

namespace {

constexpr const char* kUsage =
    "usage: revreplay accuracy --out DIR [--preset reference|paper] [--trajectory traj.csv] [--seed N]\n"
    "                          [--dts ...] [--rtols ...] [--reference-rtol 1e-10]\n\n"
    "Writes DIR/accuracy.csv (error of every run per state block at the comparison times, wall\n"
    "time, steps), DIR/accuracy.json (times, fitted orders) and DIR/manifest.json.";

po::options_description accuracy_options() {
  po::options_description desc("accuracy options");
  desc.add_options()
      ("out", po::value<std::string>(), "output directory")
      ("trajectory", po::value<std::string>(),
       "trajectory CSV (default: DATA/validation/trajectories/winding_two_goals.csv, a winding path with a wall hit, "
       "two goal visits with replay and a new start; DATA is the installed share/revreplay or the source tree)")
      ("seed", po::value<std::string>()->default_value("1"), "seed of the initial weights")
      ("dts", po::value<std::string>()->default_value("0.02,0.01,0.005,0.002,0.001,0.0005,0.0001"), "Euler steps (s)")
      ("rtols", po::value<std::string>()->default_value("1e-3,1e-4,1e-5,1e-6,1e-7,1e-8,1e-9"), "CVODE tolerances")
      ("reference-rtol", po::value<double>()->default_value(1e-10), "reference CVODE rtol (confirmed at a tenth)")
      ("quiet", "no progress lines");
  add_output_options(desc, false);
  add_model_options(desc);
  return desc;
}

experiment::AccuracySpec accuracy_spec(const po::variables_map& vm) {
  experiment::AccuracySpec spec;
  spec.seed = seed_option(vm);
  spec.dts = parse_number_list(vm["dts"].as<std::string>(), "dts");
  spec.rtols = parse_number_list(vm["rtols"].as<std::string>(), "rtols");
  spec.ref_rtol = vm["reference-rtol"].as<double>();
  spec.check_rtol = spec.ref_rtol / 10;
  for (double d : spec.dts)
    if (!(d > 0 && d <= 1)) throw InputError("--dts value " + number_fixed(d) + " must be in (0, 1]");
  for (double r : spec.rtols)
    if (!(r > 0 && r < 1)) throw InputError("--rtols value " + number_fixed(r) + " must be in (0, 1)");
  if (!(spec.ref_rtol > 0 && spec.ref_rtol < 1e-6)) throw InputError("--reference-rtol must be in (0, 1e-6)");
  return spec;
}

// accuracy.csv: one row per run, the error of each state block.
std::string accuracy_csv(const experiment::AccuracyResult& r) {
  std::string csv = "method,value,wall_seconds,steps,rhs_evals";
  for (const char* b : experiment::kBlockNames) {
    csv += ",err_";
    csv += b;
  }
  csv += ",err_dW\n";
  for (const auto& row : r.rows) {
    csv += row.method;
    csv += ',';
    io::append_number(csv, row.value);
    csv += ",";
    io::append_number(csv, row.wall_seconds);
    csv += ',';
    csv += std::to_string(row.steps);
    csv += ',';
    csv += std::to_string(row.rhs_evals);
    for (double e : row.err) {
      csv += ",";
      io::append_number(csv, e);
    }
    csv += ",";
    io::append_number(csv, row.err_dW);
    csv += "\n";
  }
  return csv;
}

void print_summary(const experiment::AccuracySpec& spec, const experiment::AccuracyResult& r, const std::string& out) {
  std::cerr << "accuracy: reference (rtol " << spec.ref_rtol << ") vs rtol " << spec.check_rtol << ": "
            << r.reference_vs_tighter << "; ";
  if (std::isfinite(r.euler_order) && std::isfinite(r.published_order))
    std::cerr << "Euler order " << r.euler_order << " (plain), " << r.published_order << " (published stepper)";
  else
    std::cerr << "Euler orders not fitted (they need two --dts <= 0.005 s; null in accuracy.json)";
  std::cerr << "; wrote " << out << "\n";
}

}  // namespace

int cmd_accuracy(int argc, char** argv) {
  po::options_description desc = accuracy_options();
  po::variables_map vm;
  if (!parse(argc, argv, desc, vm, kUsage)) return 0;
  if (!vm.count("out")) throw InputError("--out is required (see --help)");
  const io::ResolvedConfig rc = resolve_model(vm);
  const std::string traj = vm.count("trajectory") ? vm["trajectory"].as<std::string>()
                                                   : data_file("validation/trajectories/winding_two_goals.csv");
  const std::vector<sim::TrajectoryRow> rows = io::read_trajectory(traj);
  experiment::AccuracySpec spec = accuracy_spec(vm);
  io::Json inputs;
  inputs.str("trajectory", traj).str("trajectory_sha256", io::file_sha256(traj, "--trajectory"));
  add_model_input_digests(vm, inputs);
  std::vector<std::string> input_files = model_input_paths(vm);
  input_files.push_back(traj);
  const std::unique_ptr<io::OutputDir> dir = claim_output(vm, {"accuracy", input_files, true, false});
  const std::string out = dir->out();  // the staging directory, swapped in by commit()
  spec.stop = &interrupt_flag();

  const experiment::AccuracyResult r = experiment::run_accuracy(rc.params, rows, spec, !vm.count("quiet"));
  throw_if_interrupted();
  io::write_text(out + "/accuracy.csv", accuracy_csv(r));
  io::Json j;
  j.numbers("comparison_times_s", r.times)
      .numbers("reward_onsets_s", r.reward_onsets)
      .numbers("wall_onsets_s", r.wall_onsets)
      .numbers("pose_jumps_s", r.pose_jumps)
      .num("reference_rtol", spec.ref_rtol)
      .num("reference_vs_tighter_max_block_error", r.reference_vs_tighter)
      .num("euler_plain_fitted_order", r.euler_order)
      .num("euler_published_fitted_order", r.published_order);
  io::write_text(out + "/accuracy.json", j.dump() + "\n");
  io::Json m = manifest_head("accuracy", argc, argv);
  m.str("preset", rc.preset)
      .integer("seed", static_cast<long long>(spec.seed))
      .raw("inputs", inputs.dump())
      .raw("config", io::params_json(rc.params))
      .raw("result", j.dump());
  io::write_text(out + "/manifest.json", io::seal(m.dump()));
  dir->commit();  // the commit point: a signal before it leaves the directory as it was
  print_summary(spec, r, dir->path());
  return 0;
}

}  // namespace revreplay::cli
