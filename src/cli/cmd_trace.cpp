// revreplay trace: drive the network along a prescribed trajectory (sim/trace.hpp) and record it.
#include <chrono>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <iterator>
#include <memory>
#include <set>
#include <utility>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "common/number.hpp"
#include "io/csv.hpp"
#include "io/h5_describe.hpp"
#include "io/hdf5.hpp"
#include "io/manifest.hpp"
#include "sim/trace.hpp"
#include "version.hpp"

namespace revreplay::cli {
namespace {

constexpr const char* kUsage =
    "usage: revreplay trace --trajectory traj.csv --out DIR [--preset reference|paper]\n"
    "                       [--integrator cvode|euler] [--dt 0.01] [--rtol 1e-6] [--atol ...]\n"
    "                       [--weights W.csv] [--seed N] [--replay on|off] [--tau-e S] [--eta X]\n"
    "                       [--sample-dt 0.01] [--snapshot-at t1,t2,...] [--format csv|hdf5]\n"
    "                       [--set key=value ...]\n"
    "\n"
    "Drives the network along a prescribed trajectory (header t,x,y,theta,reward) and writes one CSV\n"
    "per quantity, the final weights and eligibility, snapshots, events.csv and manifest.json\n"
    "(--format hdf5: the same numbers as datasets of one file, trace.h5, and manifest.json).";

// The network's size (place.grid_n, action.count): every block's length and the CSV headers.
struct NetSize {
  int action, place;
  explicit NetSize(const model::Params& p) : action(p.action_count), place(model::place_count(p)) {}
  int syn() const { return action * place; }
};

// Nothing non-finite is ever written: the first bad value stops the trace (exit 3).
void check_finite(double t, const char* block, const double* v, int n) {
  for (int i = 0; i < n; ++i)
    if (!std::isfinite(v[i]))
      throw NumericalError("non-finite value at t = " + number_fixed(t) + " s: " + block + "_" + std::to_string(i) +
                           " = " + number_fixed(v[i]) + " (a step too large for the dynamics? try a smaller --dt or CVODE)");
}
void check_matrix(double t, const char* block, const double* W, const NetSize& z) {
  for (int n = 0; n < z.syn(); ++n)
    if (!std::isfinite(W[n]))
      throw NumericalError("non-finite value at t = " + number_fixed(t) + " s: " + block + "[action " +
                           std::to_string(n % z.action) + ", place " + std::to_string(n / z.action) + "]");
}
void check_sample(const sim::TraceSample& s, const NetSize& z) {
  const int kAction = z.action, kPlace = z.place;
  check_finite(s.t, "rate", s.x, kPlace);
  check_finite(s.t, "I", s.I, kPlace);
  check_finite(s.t, "psi", s.psi, kPlace);
  check_finite(s.t, "D", s.D, kPlace);
  check_finite(s.t, "F", s.F, kPlace);
  check_finite(s.t, "I_place", s.place_input, kPlace);
  check_finite(s.t, "ytilde", s.ytilde, kAction);
  check_finite(s.t, "y", s.y, kAction);
}

// Streams every sample into the per-quantity CSVs.
class CsvSink final : public sim::TraceSink {
 public:
  CsvSink(const std::string& dir, const std::vector<std::string>& snap_tokens, const NetSize& z)
      : dir_(dir), tokens_(snap_tokens), z_(z) {
    const int kAction = z.action, kPlace = z.place;
    rates_ = io::CsvWriter(dir + "/rates.csv", io::series_header("rate", kPlace));
    currents_ = io::CsvWriter(dir + "/currents.csv", io::series_header("I", kPlace));
    psi_ = io::CsvWriter(dir + "/psi.csv", io::series_header("psi", kPlace));
    d_ = io::CsvWriter(dir + "/stp_d.csv", io::series_header("D", kPlace));
    f_ = io::CsvWriter(dir + "/stp_f.csv", io::series_header("F", kPlace));
    place_ = io::CsvWriter(dir + "/place_input.csv", io::series_header("I_place", kPlace));
    ymean_ = io::CsvWriter(dir + "/action_mean.csv", io::series_header("ytilde", kAction));
    y_ = io::CsvWriter(dir + "/action.csv", io::series_header("y", kAction));
    events_ = io::CsvWriter(dir + "/events.csv", "t,event");
  }
  void sample(const sim::TraceSample& s) override {
    const int kAction = z_.action, kPlace = z_.place;
    check_sample(s, z_);
    rates_.row(s.t, s.x, kPlace);
    currents_.row(s.t, s.I, kPlace);
    psi_.row(s.t, s.psi, kPlace);
    d_.row(s.t, s.D, kPlace);
    f_.row(s.t, s.F, kPlace);
    place_.row(s.t, s.place_input, kPlace);
    ymean_.row(s.t, s.ytilde, kAction);
    y_.row(s.t, s.y, kAction);
  }
  void event(double t, const std::string& name) override {
    std::string line;
    io::append_number(line, t);
    events_.line(line + "," + name);
  }
  void snapshot(std::size_t k, double t, const double* W, const double* e) override {
    check_matrix(t, "W", W, z_);
    check_matrix(t, "e", e, z_);
    (void)t;
    io::write_matrix(dir_ + "/weights_t" + tokens_[k] + ".csv", W, z_.action, z_.place);
    io::write_matrix(dir_ + "/elig_t" + tokens_[k] + ".csv", e, z_.action, z_.place);
    written_.push_back("weights_t" + tokens_[k] + ".csv");
    written_.push_back("elig_t" + tokens_[k] + ".csv");
  }
  void commit() {
    for (io::CsvWriter* w : {&rates_, &currents_, &psi_, &d_, &f_, &place_, &ymean_, &y_, &events_}) w->commit();
  }
  const std::vector<std::string>& snapshot_files() const { return written_; }

 private:
  std::string dir_;
  std::vector<std::string> tokens_;
  NetSize z_;
  std::vector<std::string> written_;
  io::CsvWriter rates_, currents_, psi_, d_, f_, place_, ymean_, y_, events_;
};

// An A x N matrix (column-major in memory) in the CSV's layout: row i = action cell i,
// column j = place cell j, row-major.
std::vector<double> action_by_place(const double* W_colmajor, const NetSize& z) {
  const int kAction = z.action, kPlace = z.place;
  std::vector<double> out(std::size_t(kAction) * kPlace);
  for (int i = 0; i < kAction; ++i)
    for (int j = 0; j < kPlace; ++j) out[std::size_t(i) * kPlace + j] = W_colmajor[std::size_t(j) * kAction + i];
  return out;
}

// The same numbers as CsvSink, as datasets of one HDF5 file (docs/cli.md, "trace.h5"): /t, one
// [T, n] dataset per CSV named after it (the CSVs' t column is /t), the snapshots, /events/t
// and /events/name (written by finish()).
class Hdf5Sink final : public sim::TraceSink {
 public:
  Hdf5Sink(io::H5File& h5, const std::vector<std::string>& snap_tokens, const NetSize& z)
      : h5_(h5), tokens_(snap_tokens), z_(z) {
    h5_.create_rows("t");
    for (const auto& [name, action] : kSeries) h5_.create_rows(name, std::size_t(action ? z.action : z.place));
  }
  void sample(const sim::TraceSample& s) override {
    check_sample(s, z_);
    h5_.append_rows("t", &s.t);
    const double* v[] = {s.x, s.I, s.psi, s.D, s.F, s.place_input, s.ytilde, s.y};
    for (std::size_t k = 0; k < std::size(kSeries); ++k) h5_.append_rows(kSeries[k].first, v[k]);
  }
  void event(double t, const std::string& name) override {
    event_t_.push_back(t);
    event_name_.push_back(name);
  }
  void snapshot(std::size_t k, double t, const double* W, const double* e) override {
    check_matrix(t, "W", W, z_);
    check_matrix(t, "e", e, z_);
    const std::size_t A = std::size_t(z_.action), N = std::size_t(z_.place);
    h5_.write("weights_t" + tokens_[k], action_by_place(W, z_).data(), A, N);
    h5_.write("elig_t" + tokens_[k], action_by_place(e, z_).data(), A, N);
  }
  void finish(const double* W_final, const double* e_final) {
    const std::size_t A = std::size_t(z_.action), N = std::size_t(z_.place);
    h5_.write("weights_final", action_by_place(W_final, z_).data(), A, N);
    h5_.write("elig_final", action_by_place(e_final, z_).data(), A, N);
    h5_.write("events/t", event_t_.data(), event_t_.size());
    h5_.write_strings("events/name", event_name_);
  }

 private:
  // In the order of TraceSample's blocks in sample(): x, I, psi, D, F, place_input, ytilde, y
  // (true: a block of the action cells, false: of the place cells).
  static constexpr std::pair<const char*, bool> kSeries[] = {
      {"rates", false}, {"currents", false}, {"psi", false},        {"stp_d", false},
      {"stp_f", false}, {"place_input", false}, {"action_mean", true}, {"action", true}};
  io::H5File& h5_;
  std::vector<std::string> tokens_;
  NetSize z_;
  std::vector<double> event_t_;
  std::vector<std::string> event_name_;
};

po::options_description trace_options() {
  po::options_description desc("trace options");
  desc.add_options()
      ("trajectory", po::value<std::string>(), "trajectory CSV (t,x,y,theta,reward)")
      ("bag", po::value<std::string>(), "instead of --trajectory: a rosbag of a robot run (docs/ros.md; a build with ROS)")
      ("pose-topic", po::value<std::string>(), "--bag: the pose topic, Pose2D or nav_msgs/Odometry (default /<$MIRO_ROBOT_NAME or miro>/sensors/body_pose)")
      ("reward-topic", po::value<std::string>(), "--bag: the reward topic, std_msgs/UInt8 (default: the goal test on the pose)")
      ("out", po::value<std::string>(), "output directory")
      ("weights", po::value<std::string>(), "initial weights CSV, action.count rows x place.grid_n^2 columns (72 x 100 by default; default: drawn from --seed)")
      ("seed", po::value<std::string>()->default_value("1"), "seed of the initial weights and of any decision sampling")
      ("sample-dt", po::value<double>()->default_value(0.01), "sampling interval of the recordings (s)")
      ("snapshot-at", po::value<std::string>(), "comma-separated times for weights_t<t>.csv / elig_t<t>.csv")
      ("max-output-gb", po::value<double>()->default_value(4.0), "refuse to write more than this many GB of recordings")
      ("format", po::value<std::string>()->default_value("csv"),
       "csv (one file per quantity) or hdf5 (one compressed file, trace.h5, with the same numbers)");
  add_output_options(desc, false);
  add_model_options(desc);
  return desc;
}

// --snapshot-at: the times (each within the trajectory, none twice) and their tokens as given.
std::vector<std::string> snapshot_times(const po::variables_map& vm, const std::vector<sim::TrajectoryRow>& rows,
                                        sim::TraceSpec& spec) {
  std::vector<std::string> tokens;
  if (!vm.count("snapshot-at")) return tokens;
  spec.snapshot_times = parse_number_list(vm["snapshot-at"].as<std::string>(), "snapshot-at", &tokens);
  std::set<std::string> unique;
  for (std::size_t k = 0; k < tokens.size(); ++k) {
    if (spec.snapshot_times[k] < rows.front().t)
      throw InputError("--snapshot-at " + tokens[k] + " is before the first sample (t = " + number_fixed(rows.front().t) + ")");
    if (!unique.insert(tokens[k]).second) throw InputError("--snapshot-at " + tokens[k] + " is given twice");
  }
  return tokens;
}

// What the recordings will take: one row of 6 N + 2 A + 1 numbers per sample (745 by default),
// ~21 bytes each as text, at most 8 in HDF5 before compression; refused above --max-output-gb.
void check_output_size(const po::variables_map& vm, const model::Params& p, const std::vector<sim::TrajectoryRow>& rows,
                       double sample_dt, bool hdf5) {
  const double span = rows.back().t - rows.front().t;
  const bool published = model::published_loop(p);
  double samples = std::floor(span / sample_dt) + 1;
  if (published) samples = std::min(samples, double(rows.size()));
  const double per_row = (6.0 * model::place_count(p) + 2.0 * p.action_count + 1.0) * (hdf5 ? 8.0 : 21.0);
  const double bytes = samples * per_row;
  const double limit = vm["max-output-gb"].as<double>();
  if (!(limit > 0)) throw InputError("--max-output-gb must be > 0");
  if (bytes > limit * 1e9) {
    const double dt_needed = span / std::max(1.0, limit * 1e9 / per_row);
    throw InputError("the recordings would take about " + number_fixed(bytes / 1e9, 1) + " GB (" + number_fixed(samples, 0) +
                     " samples); raise --sample-dt to at least " + number_general(dt_needed, 3) + " s, or --max-output-gb");
  }
}

// The recordings' sink: CSV files or one HDF5 file; each removes its .tmp files unless committed.
struct Sinks {
  std::unique_ptr<CsvSink> csv;
  std::unique_ptr<io::H5File> h5;
  std::unique_ptr<Hdf5Sink> h5sink;
  sim::TraceSink* sink = nullptr;
  NetSize z;
  Sinks(bool hdf5, const std::string& out, const std::vector<std::string>& tokens, const NetSize& size) : z(size) {
    if (hdf5) {
      h5 = std::make_unique<io::H5File>(out + "/trace.h5");
      h5sink = std::make_unique<Hdf5Sink>(*h5, tokens, z);
      sink = h5sink.get();
    } else {
      csv = std::make_unique<CsvSink>(out, tokens, z);
      sink = csv.get();
    }
  }
  void finish(const std::string& out, const sim::TraceResult& res) {
    if (h5sink) {
      h5sink->finish(res.W_final.data(), res.e_final.data());
    } else {
      io::write_matrix(out + "/weights_final.csv", res.W_final.data(), z.action, z.place);
      io::write_matrix(out + "/elig_final.csv", res.e_final.data(), z.action, z.place);
      csv->commit();
    }
  }
  std::vector<std::string> files() const {
    if (h5) return {"trace.h5"};
    std::vector<std::string> f = {"rates.csv", "currents.csv", "psi.csv", "stp_d.csv", "stp_f.csv",
                                  "place_input.csv", "action_mean.csv", "action.csv", "weights_final.csv",
                                  "elig_final.csv", "events.csv"};
    for (const auto& s : csv->snapshot_files()) f.push_back(s);
    return f;
  }
};

struct TraceManifest {
  int argc;
  char** argv;
  const io::ResolvedConfig& rc;
  std::uint64_t seed;
  const io::Json& inputs;
  const std::vector<std::string>& tokens;
  const sim::TraceSpec& spec;
};

std::string trace_manifest(const TraceManifest& r, const sim::TraceResult& res, double simulated, double wall,
                           const std::vector<std::string>& files) {
  io::Json overrides;
  for (const auto& [k, v] : r.rc.overrides) overrides.str(k, v);
  io::Json run;
  run.str("integrator", res.integrator)
      .raw("integrator_stats", io::stats_json(res.stats))
      .integer("samples", res.samples)
      .integer("pose_jumps", res.pose_jumps)
      .num("sample_dt", r.spec.sample_dt)
      .num("simulated_seconds", simulated)
      .num("exploration_seconds", res.explore_seconds)
      .num("reward_seconds", res.reward_seconds)
      .num("exploration_wall_seconds", res.explore_wall)
      .num("reward_wall_seconds", res.reward_wall)
      .num("wall_seconds", wall)
      .num("real_time_factor", wall > 0 ? simulated / wall : 0);
  io::Json m = manifest_head("trace", r.argc, r.argv, io::now_utc());
  m.str("preset", r.rc.preset)
      .raw("overrides", overrides.dump())
      .integer("seed", static_cast<long long>(r.seed))
      .raw("inputs", r.inputs.dump())
      .strings("snapshot_at", r.tokens)
      .raw("config", io::params_json(r.rc.params))
      .raw("run", run.dump())
      .strings("files", files);
  return io::seal(m.dump());
}

std::string bag_pose_topic(const po::variables_map& vm) {
  if (vm.count("pose-topic")) return vm["pose-topic"].as<std::string>();
  const char* env = std::getenv("MIRO_ROBOT_NAME");
  std::string topic(1, '/');  // (appended, not "/" + ...: GCC 12 warns falsely on that, -Wrestrict)
  topic.append(env && *env ? env : "miro").append("/sensors/body_pose");
  return topic;
}

// --bag's trajectory (src/ros/bag.cpp), or the reason this build cannot read one.
BagTrajectory bag_trajectory(const po::variables_map& vm, const std::string& path, const model::Params& p) {
#ifdef REVREPLAY_HAVE_ROS
  return read_bag_trajectory(path, bag_pose_topic(vm), vm.count("reward-topic") ? vm["reward-topic"].as<std::string>() : "", p);
#else
  (void)vm, (void)path, (void)p;
  throw InputError("--bag needs a revreplay built with ROS (cmake -DREVREPLAY_ROS=ON; scripts/setup.sh installs ROS)");
#endif
}

}  // namespace

int cmd_trace(int argc, char** argv) {
  po::options_description desc = trace_options();
  po::variables_map vm;
  if (!parse(argc, argv, desc, vm, kUsage)) return 0;

  // ---- everything is validated before anything is written
  if (vm.count("trajectory") == vm.count("bag")) throw InputError("give one of --trajectory and --bag (see --help)");
  if (!vm.count("bag") && (vm.count("pose-topic") || vm.count("reward-topic")))
    throw InputError(std::string(vm.count("pose-topic") ? "--pose-topic" : "--reward-topic") + " applies to --bag, which is not given");
  if (!vm.count("out")) throw InputError("--out is required (see --help)");
  const std::string format = vm["format"].as<std::string>();
  if (format != "csv" && format != "hdf5")
    throw InputError("--format '" + io::shown(format) + "' is not one of csv|hdf5");
  const bool hdf5 = format == "hdf5";
  const io::ResolvedConfig rc = resolve_model(vm);
  const std::string traj_path = vm.count("bag") ? vm["bag"].as<std::string>() : vm["trajectory"].as<std::string>();
  BagTrajectory bag;
  if (vm.count("bag")) bag = bag_trajectory(vm, traj_path, rc.params);
  const std::vector<sim::TrajectoryRow> rows = vm.count("bag") ? bag.rows : io::read_trajectory(traj_path);
  const model::Network net(rc.params);
  const std::uint64_t seed = seed_option(vm);
  const std::string weights_source = vm.count("weights") ? vm["weights"].as<std::string>() : "seed";
  const std::vector<double> W0 = vm.count("weights") ? io::read_weights(weights_source, net.n_action(), net.n_place()) : sim::random_weights(net, seed);
  sim::TraceSpec spec;
  spec.seed = seed;
  spec.sample_dt = vm["sample-dt"].as<double>();
  if (!(spec.sample_dt > 0) || !std::isfinite(spec.sample_dt))
    throw InputError("--sample-dt value '" + number_fixed(spec.sample_dt) + "' must be > 0");
  const std::vector<std::string> tokens = snapshot_times(vm, rows, spec);
  check_output_size(vm, rc.params, rows, spec.sample_dt, hdf5);
  io::Json inputs;
  if (vm.count("bag"))
    inputs.str("bag", traj_path).str("bag_sha256", io::file_sha256(traj_path, "--bag")).str("pose_topic", bag_pose_topic(vm))
        .str("pose_type", bag.pose_type).str("reward_topic", vm.count("reward-topic") ? vm["reward-topic"].as<std::string>() : "")
        .integer("pose_messages", bag.messages).integer("dropped_messages", bag.dropped).integer("rows", long(rows.size()));
  else
    inputs.str("trajectory", traj_path).str("trajectory_sha256", io::file_sha256(traj_path, "--trajectory")).integer("rows", long(rows.size()));
  inputs.str("weights", weights_source);
  if (weights_source != "seed") inputs.str("weights_sha256", io::file_sha256(weights_source, "--weights"));
  add_model_input_digests(vm, inputs);
  std::vector<std::string> input_files = model_input_paths(vm);
  input_files.push_back(traj_path);
  if (weights_source != "seed") input_files.push_back(weights_source);
  const std::unique_ptr<io::OutputDir> dir = claim_output(vm, {"trace", input_files, true, false});
  const std::string out = dir->out();  // the staging directory, swapped in by commit()

  // ---- run
  spec.stop = &interrupt_flag();
  const auto started = std::chrono::steady_clock::now();
  Sinks sinks(hdf5, out, tokens, NetSize(rc.params));
  if (vm.count("bag")) io::write_text(out + "/trajectory.csv", bag.csv);  // the rows the bag gave
  const sim::TraceResult res = sim::run_trace(net, rows, W0.data(), spec, *sinks.sink);
  if (res.interrupted) throw_if_interrupted();
  const double wall = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();
  check_matrix(rows.back().t, "W", res.W_final.data(), sinks.z);
  check_matrix(rows.back().t, "e", res.e_final.data(), sinks.z);
  sinks.finish(out, res);

  const double simulated = rows.back().t - rows.front().t;
  std::vector<std::string> files = sinks.files();
  if (vm.count("bag")) files.push_back("trajectory.csv");
  const std::string manifest = trace_manifest({argc, argv, rc, seed, inputs, tokens, spec}, res, simulated, wall, files);
  if (hdf5) {
    io::describe_trace_h5(*sinks.h5, rc.params, tokens);
    sinks.h5->attr("manifest", manifest);
    sinks.h5->attr("version", kVersion);
    sinks.h5->attr("git_revision", kGitRevision);
    sinks.h5->commit();
  }
  io::write_text(out + "/manifest.json", manifest);
  dir->commit();  // the commit point: a signal before it leaves the directory as it was
  std::cerr << "trace: " << rows.size() << " rows, " << simulated << " s simulated in " << wall << " s ("
            << (wall > 0 ? simulated / wall : 0) << "x real time, " << res.integrator << "), wrote " << dir->path() << "\n";
  return 0;
}

}  // namespace revreplay::cli
