// revreplay replay-analysis: replay sequences on prescribed and closed-loop paths, with and
// without global inhibition, across tau_e, psi_max and path length; and event-timing errors
// (experiment/replay_study.hpp).
#include <filesystem>
#include <iostream>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "experiment/replay_study.hpp"
#include "io/csv.hpp"
#include "io/manifest.hpp"

namespace revreplay::cli {
namespace {

std::string num(double v) {
  std::string s;
  io::append_number(s, v);
  return s;
}

// tau_e and psi_max values must lie in their parameters' ranges (the same messages as --set).
void check_condition_values(const model::Params& params, const std::vector<double>& taus, const std::vector<double>& psis) {
  model::Params probe = params;
  for (double te : taus) io::apply_override(probe, "learn.tau_e=" + num(te), "--tau-es value " + num(te));
  for (double pm : psis) {
    io::apply_override(probe, "psi.max=" + num(pm), "--psi-maxes value " + num(pm));
    model::Params q = params;
    q.psi_max = pm;
    try {
      model::validate(q);
    } catch (const InputError& e) {
      throw InputError("--psi-maxes value " + num(pm) + ": " + e.what());
    }
  }
}

std::string events_csv(const std::vector<experiment::ReplayEvent>& events) {
  std::string csv = "source,condition,path_length_m,visited,replayed,fraction,rank_correlation,onset_latency_s,"
                    "duration_s,replay_speed_m_per_s,compression,mean_peak_rate_hz\n";
  for (const auto& e : events)
    csv += e.source + "," + e.condition + "," + num(e.path_length) + "," + std::to_string(e.visited) + "," +
           std::to_string(e.replayed) + "," + num(e.fraction) + "," + num(e.rank_correlation) + "," +
           num(e.onset_latency) + "," + num(e.duration) + "," + num(e.replay_speed) + "," + num(e.compression) + "," +
           num(e.mean_peak_rate) + "\n";
  return csv;
}

std::string timing_csv(const std::vector<experiment::ReplayTiming>& timing) {
  std::string csv = "source,kind,cell,exact_s,grid_s,error_s\n";
  for (const auto& r : timing)
    csv += r.source + "," + r.kind + "," + std::to_string(r.cell) + "," + num(r.exact) + "," + num(r.grid) + "," +
           num(r.error) + "\n";
  return csv;
}

std::string raster_csv(const sim::RateSeries& rates) {
  std::string r = io::series_header("rate", rates.n) + "\n";
  for (std::size_t k = 0; k < rates.t.size(); ++k) {
    std::string line;
    io::append_number(line, rates.t[k]);
    for (int c = 0; c < rates.n; ++c) {
      line += ',';
      io::append_number(line, rates.x[k][std::size_t(c)]);
    }
    r += line + "\n";
  }
  return r;
}

}  // namespace

int cmd_replay_analysis(int argc, char** argv) {
  po::options_description desc("replay-analysis options");
  desc.add_options()
      ("out", po::value<std::string>(), "output directory")
      ("inhibition", po::value<std::string>()->default_value("both"), "global inhibition: on|off|both")
      ("lengths", po::value<std::string>()->default_value("0.4,0.8,1.2"), "straight path lengths (m)")
      ("tau-es", po::value<std::string>()->default_value("0.04,1"), "eligibility time constants to compare (s)")
      ("psi-maxes", po::value<std::string>()->default_value("2,4,6"), "intrinsic plasticity ceilings to compare")
      ("path", po::value<std::vector<std::string>>()->composing(), "prescribed trajectory CSV(s) with goal visits")
      ("runs", po::value<int>()->default_value(3), "closed-loop experiments whose trial paths are analysed")
      ("seed", po::value<std::string>()->default_value("1"), "seed");
  add_output_options(desc, false);
  add_model_options(desc);
  po::variables_map vm;
  if (!parse(argc, argv, desc, vm,
             "usage: revreplay replay-analysis --out DIR [--preset ...] [--inhibition on|off|both] [--lengths ...]\n"
             "                                 [--tau-es ...] [--psi-maxes ...] [--path traj.csv ...] [--runs N]\n\n"
             "Writes DIR/replay_events.csv, DIR/timing.csv, DIR/raster_inhibition_{off,on}.csv, manifest.json."))
    return 0;
  if (!vm.count("out")) throw InputError("--out is required (see --help)");
  const io::ResolvedConfig rc = resolve_model(vm);
  experiment::ReplayStudySpec spec;
  spec.inhibition = vm["inhibition"].as<std::string>();
  if (spec.inhibition != "on" && spec.inhibition != "off" && spec.inhibition != "both")
    throw InputError("--inhibition '" + spec.inhibition + "' is not one of on|off|both");
  spec.lengths = parse_number_list(vm["lengths"].as<std::string>(), "lengths");
  spec.tau_es = parse_number_list(vm["tau-es"].as<std::string>(), "tau-es");
  spec.psi_maxes = parse_number_list(vm["psi-maxes"].as<std::string>(), "psi-maxes");
  for (double L : spec.lengths)
    if (!(L > 0.05 && L < 1.5)) throw InputError("--lengths value " + num(L) + " must be in (0.05, 1.5) m (inside the arena)");
  check_condition_values(rc.params, spec.tau_es, spec.psi_maxes);
  std::vector<std::string> paths;
  if (vm.count("path")) paths = vm["path"].as<std::vector<std::string>>();
  for (const auto& f : paths) spec.paths.emplace_back(std::filesystem::path(f).stem().string(), io::read_trajectory(f));
  spec.runs = vm["runs"].as<int>();
  if (spec.runs < 0 || spec.runs > 1000) throw InputError("--runs " + std::to_string(spec.runs) + " must be in [0, 1000]");
  spec.seed = seed_option(vm);
  io::Json inputs;
  std::vector<std::string> path_sums;
  for (const auto& f : paths) path_sums.push_back(io::file_sha256(f, "--path"));
  inputs.strings("paths", paths).strings("paths_sha256", path_sums);
  add_model_input_digests(vm, inputs);
  std::vector<std::string> input_files = model_input_paths(vm);
  input_files.insert(input_files.end(), paths.begin(), paths.end());
  const std::unique_ptr<io::OutputDir> dir = claim_output(vm, {"replay-analysis", input_files, true, false});
  const std::string out = dir->out();  // the staging directory, swapped in by commit()
  spec.stop = &interrupt_flag();

  const experiment::ReplayStudyResult res = experiment::run_replay_study(rc.params, spec);

  for (const auto& r : res.rasters) io::write_text(out + "/raster_" + r.condition + ".csv", raster_csv(r.rates));
  io::write_text(out + "/replay_events.csv", events_csv(res.events));
  io::write_text(out + "/timing.csv", timing_csv(res.timing));
  io::Json m = manifest_head("replay-analysis", argc, argv);
  m.str("preset", rc.preset)
      .integer("seed", static_cast<long long>(spec.seed))
      .raw("inputs", inputs.dump())
      .raw("config", io::params_json(rc.params))
      .integer("events", long(res.events.size()));
  io::write_text(out + "/manifest.json", io::seal(m.dump()));
  dir->commit();  // the commit point: a signal before it leaves the directory as it was
  std::cerr << "replay-analysis: " << res.events.size() << " replay events, wrote " << dir->path() << "\n";
  return 0;
}

}  // namespace revreplay::cli
