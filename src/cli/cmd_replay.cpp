// revreplay replay-analysis: replay sequences on prescribed and closed-loop paths, with and
// without global inhibition, across tau_e, psi_max and path length; and event-timing errors
// (experiment/replay_study.hpp).
#include <cmath>
#include <filesystem>
#include <iostream>
#include <map>
#include <numbers>

#include "cli/common.hpp"
#include "experiment/replay_study.hpp"
#include "io/csv.hpp"
#include "io/manifest.hpp"
#include "model/errors.hpp"
#include "sim/closed_loop.hpp"

namespace revreplay::cli {
namespace {

std::string num(double v) {
  std::string s;
  io::append_number(s, v);
  return s;
}

// Records the poses and events of each trial of a closed-loop experiment.
struct TrialPaths final : sim::ExperimentObserver {
  std::map<int, std::vector<sim::TrajectoryRow>> rows;
  std::map<int, double> goal, start;
  bool wants_poses() const override { return true; }
  void trial_start(const sim::ExperimentSpec&, int trial, const double*) override { start[trial] = -1; }
  void pose(const sim::ExperimentSpec&, int trial, double t, const body::Pose& q, int reward) override {
    if (start[trial] < 0) start[trial] = t;
    rows[trial].push_back({t, q.x, q.y, q.theta, reward});
  }
  void event(const sim::ExperimentSpec&, int trial, double t, const std::string& name) override {
    if (name == "goal" && !goal.count(trial)) goal[trial] = t;
  }
};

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
      ("seed", po::value<unsigned long long>()->default_value(1), "seed");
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
  const std::string inh = vm["inhibition"].as<std::string>();
  if (inh != "on" && inh != "off" && inh != "both") throw InputError("--inhibition '" + inh + "' is not one of on|off|both");
  const std::vector<double> lengths = parse_number_list(vm["lengths"].as<std::string>(), "lengths");
  const std::vector<double> taus = parse_number_list(vm["tau-es"].as<std::string>(), "tau-es");
  const std::vector<double> psis = parse_number_list(vm["psi-maxes"].as<std::string>(), "psi-maxes");
  for (double L : lengths)
    if (!(L > 0.05 && L < 1.5)) throw InputError("--lengths value " + num(L) + " must be in (0.05, 1.5) m (inside the arena)");
  // tau_e and psi_max values must lie in their parameters' ranges (the same messages as --set).
  {
    model::Params probe = rc.params;
    for (double te : taus) io::apply_override(probe, "learn.tau_e=" + num(te), "--tau-es value " + num(te));
    for (double pm : psis) {
      io::apply_override(probe, "psi.max=" + num(pm), "--psi-maxes value " + num(pm));
      model::Params q = rc.params;
      q.psi_max = pm;
      try {
        model::validate(q);
      } catch (const InputError& e) {
        throw InputError("--psi-maxes value " + num(pm) + ": " + e.what());
      }
    }
  }
  std::vector<std::string> paths;
  if (vm.count("path")) paths = vm["path"].as<std::vector<std::string>>();
  std::vector<std::vector<sim::TrajectoryRow>> path_rows;
  for (const auto& f : paths) path_rows.push_back(io::read_trajectory(f));
  const int runs = vm["runs"].as<int>();
  if (runs < 0 || runs > 1000) throw InputError("--runs " + std::to_string(runs) + " must be in [0, 1000]");
  const std::uint64_t seed = vm["seed"].as<unsigned long long>();
  io::Json inputs;
  std::vector<std::string> path_sums;
  for (const auto& f : paths) path_sums.push_back(io::file_sha256(f, "--path"));
  inputs.strings("paths", paths).strings("paths_sha256", path_sums);
  add_model_input_digests(vm, inputs);
  const std::unique_ptr<io::OutputDir> dir = claim_output(vm, false);
  const std::string out = dir->path();
  interrupt_flag();

  model::Params base = rc.params;
  base.replay = true;
  base.integrator = model::Integrator::cvode;
  std::vector<std::pair<std::string, model::Params>> conds;
  for (const std::string& i : {std::string("off"), std::string("on")}) {
    if (inh != "both" && inh != i) continue;
    model::Params p = base;
    p.inhibition = i == "on";
    conds.emplace_back("inhibition=" + i, p);
  }
  for (double te : taus) {
    model::Params p = base;
    p.tau_e = te;
    conds.emplace_back("tau_e=" + num(te), p);
  }
  for (double pm : psis) {
    model::Params p = base;
    p.psi_max = pm;
    conds.emplace_back("psi_max=" + num(pm), p);
  }

  std::vector<experiment::ReplayEvent> events;
  std::string timing = "source,kind,cell,exact_s,grid_s,error_s\n";
  const double heading = 60.0 * std::numbers::pi / 180.0;
  for (double L : lengths) {
    throw_if_interrupted();
    const auto rows = experiment::straight_path(base, L, heading, base.reward_duration);
    const std::string src = "straight_" + num(L) + "m";
    for (const auto& [name, p] : conds) {
      sim::RateSeries rates;
      auto ev = experiment::analyse_path(p, rows, src, name, seed, &rates);
      events.insert(events.end(), ev.begin(), ev.end());
      if (L == lengths.back() && name.rfind("inhibition=", 0) == 0) {
        // Raster of the reward period for the longest path.
        std::string r = io::series_header("rate", model::kPlace) + "\n";
        for (std::size_t k = 0; k < rates.t.size(); ++k) {
          if (rates.t[k] < rows.back().t - p.reward_duration + 0.8) continue;
          std::string line;
          io::append_number(line, rates.t[k]);
          for (int c = 0; c < model::kPlace; ++c) {
            line += ',';
            io::append_number(line, rates.x[k][std::size_t(c)]);
          }
          r += line + "\n";
        }
        io::write_text(out + "/raster_" + name.substr(0, 10) + "_" + name.substr(11) + ".csv", r);
      }
    }
    // Replay peak times: CVODE (1 ms samples) against the published 10 ms stepper.
    model::Params pub = base;
    pub.integrator = model::Integrator::euler;
    pub.euler_scheme = model::EulerScheme::published;
    pub.inhibition = false;
    model::Params cv = base;
    cv.inhibition = false;
    const auto a = experiment::analyse_path(cv, rows, src, "cvode", seed);
    const auto b = experiment::analyse_path(pub, rows, src, "published", seed);
    if (!a.empty() && !b.empty()) {
      timing += src + ",replay_duration,-1," + num(a[0].duration) + "," + num(b[0].duration) + "," +
                num(b[0].duration - a[0].duration) + "\n";
      timing += src + ",onset_latency,-1," + num(a[0].onset_latency) + "," + num(b[0].onset_latency) + "," +
                num(b[0].onset_latency - a[0].onset_latency) + "\n";
    }
  }
  for (std::size_t i = 0; i < path_rows.size(); ++i)
    for (const auto& [name, p] : conds) {
      throw_if_interrupted();
      auto ev = experiment::analyse_path(p, path_rows[i], std::filesystem::path(paths[i]).stem().string(), name, seed);
      events.insert(events.end(), ev.begin(), ev.end());
    }
  // Closed-loop trials (continuous protocol, fast plain Euler network; the goal entry is exact),
  // each trial's path traced on a fresh network.
  for (int k = 0; k < runs; ++k) {
    throw_if_interrupted();
    model::Params loop = base;
    loop.integrator = model::Integrator::euler;
    loop.euler_scheme = model::EulerScheme::plain;
    loop.body_model = model::BodyModel::kinematic;
    sim::ExperimentSpec spec;
    spec.index = k;
    spec.seed = seed;
    spec.trials = 5;
    TrialPaths tp;
    const sim::ExperimentResult res = sim::run_experiment(loop, spec, &tp);
    for (const auto& r : res.trials) {
      if (r.timed_out || !tp.goal.count(r.trial)) continue;
      std::vector<sim::TrajectoryRow> rows = tp.rows[r.trial];
      if (rows.size() < 10) continue;
      const double t0 = rows.front().t;
      for (auto& row : rows) row.t -= t0;
      // Goal entry: exact (on the pose path) against the first 10 ms grid point of the trial.
      const double exact = tp.goal[r.trial] - tp.start[r.trial];
      const double grid = std::ceil(exact / 0.01 - 1e-9) * 0.01;
      timing += "run" + std::to_string(k) + "_trial" + std::to_string(r.trial) + ",goal_entry,-1," + num(exact) + "," +
                num(grid) + "," + num(grid - exact) + "\n";
      // Keep exploration and the reward rows of this visit.
      std::vector<sim::TrajectoryRow> kept;
      for (const auto& row : rows)
        if (row.t <= exact + base.reward_duration + 1e-9) kept.push_back(row);
      auto ev = experiment::analyse_path(base, kept, "run" + std::to_string(k) + "_trial" + std::to_string(r.trial),
                                         "closed_loop", seed);
      events.insert(events.end(), ev.begin(), ev.end());
    }
  }
  std::string csv = "source,condition,path_length_m,visited,replayed,fraction,rank_correlation,onset_latency_s,"
                    "duration_s,replay_speed_m_per_s,compression,mean_peak_rate_hz\n";
  for (const auto& e : events)
    csv += e.source + "," + e.condition + "," + num(e.path_length) + "," + std::to_string(e.visited) + "," +
           std::to_string(e.replayed) + "," + num(e.fraction) + "," + num(e.rank_correlation) + "," +
           num(e.onset_latency) + "," + num(e.duration) + "," + num(e.replay_speed) + "," + num(e.compression) + "," +
           num(e.mean_peak_rate) + "\n";
  io::write_text(out + "/replay_events.csv", csv);
  io::write_text(out + "/timing.csv", timing);
  io::Json m;
  m.str("tool", "revreplay")
      .str("command", "replay-analysis")
      .str("command_line", command_line(argc, argv))
      .strings("argv", argv_list(argc, argv))
      .str("cwd", current_dir())
      .raw("build", io::build_info_json())
      .str("preset", rc.preset)
      .integer("seed", static_cast<long long>(seed))
      .raw("inputs", inputs.dump())
      .raw("config", io::params_json(rc.params))
      .integer("events", long(events.size()));
  io::write_text(out + "/manifest.json", m.dump() + "\n");
  throw_if_interrupted();
  dir->commit();
  std::cerr << "replay-analysis: " << events.size() << " replay events, wrote " << out << "\n";
  return 0;
}

}  // namespace revreplay::cli
