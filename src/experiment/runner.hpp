// Many independent experiments of one condition, in parallel. Experiment k's random stream
// depends only on (seed, condition, k), so the outputs are byte-identical for any thread count.
//
// Every finished experiment is written at once, atomically (write, then rename), to
// DIR/parts/exp_<k>.csv (and its recordings); trials.csv is assembled from the parts in
// experiment order. An interrupt (SIGINT/SIGTERM) at any moment stops the experiments in flight
// and discards them (the run reports interrupted); everything finished stays, complete. Every part
// starts with the digest of its configuration (experiment/provenance.hpp), and the directory
// holds provenance.json; with resume, parts already on disk are kept and their experiments
// skipped - after checking that they, and the directory, were made by this configuration. A
// numerical failure stops only its experiment and is recorded.
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <limits>
#include <string>
#include <vector>

#include "experiment/provenance.hpp"
#include "experiment/trials.hpp"
#include "io/manifest.hpp"
#include "model/params.hpp"
#include "sim/closed_loop.hpp"

namespace revreplay::experiment {

enum class ActivityFormat { csv, hdf5 };

// What every run is: experiments 0 .. experiments-1 of one condition on `threads` workers.
struct Experiments {
  model::Params params;
  int experiments = 40;
  int trials = 20;
  std::uint64_t seed = 1;
  std::uint64_t condition = 0;     // decision noise; also the weights' and start poses' stream
  int threads = 1;
};

// What a run records beside its trials.
struct Recording {
  bool record_trajectory = false;  // DIR/trajectories/exp_<k>.csv
  bool record_weights = false;     // DIR/weights/exp_<k>_trial_<n>.csv (n = 0: initial)
  // DIR/activity/exp_<k>.csv (+ _events.csv) or exp_<k>.h5, and DIR/activity/cells.csv: pose,
  // place-cell rates and action population vector every activity_dt seconds, every phase.
  bool record_activity = false;
  double activity_dt = 0.01;
  ActivityFormat activity_format = ActivityFormat::csv;
  std::string activity_attrs;      // JSON stored in every HDF5 activity file (attribute "run")
};

// A run into a directory (`revreplay run`).
struct RunSpec : Experiments, Recording {
  std::string out;                 // directory
  bool resume = false;
  bool quiet = false;              // no progress line
  std::string label;               // progress prefix
  sim::RobotLink* robot = nullptr; // an outside robot for every experiment (ros-run), not owned
};

struct Failure {
  int experiment;
  std::string message;
};

struct RunOutcome {
  std::vector<std::vector<sim::TrialRecord>> trials;  // by experiment; empty if not finished
  std::vector<bool> done;
  std::vector<sim::TrialRecord> partial;  // the finished trials of the experiment an interrupt stopped
  std::vector<Failure> failures;
  int completed = 0;   // finished now or found on disk
  int resumed = 0;     // found on disk
  bool interrupted = false;
  double wall_seconds = 0;
  double simulated_seconds = 0;  // of the experiments run now
};

// One experiment to run: its parameters, its directory (parts/ and recordings), its spec.
struct Item : Recording {
  const model::Params* params = nullptr;
  std::string dir;
  sim::ExperimentSpec spec;
  std::string digest;  // config SHA-256 written at the top of the part
};

struct ItemsOutcome {
  std::vector<std::vector<sim::TrialRecord>> trials;  // by item (empty if not finished)
  std::vector<bool> done;
  std::vector<Failure> failures;                      // experiment = item index
  std::vector<sim::TrialRecord> partial;              // an interrupted item's finished trials
  double simulated_seconds = 0;
  std::string fatal;                                  // an I/O failure stopped the run
};

// Runs items on `threads` workers (parts written as each finishes), with a progress line.
ItemsOutcome run_items(const std::vector<Item>& items, int threads, const std::atomic<bool>& stop, bool quiet,
                       const std::string& label);
std::string part_path(const std::string& dir, int experiment);
// DIR/cells.csv: cell,x,y - the place-field centre of every cell (m), for activity files;
// returns the centres as x, y pairs.
std::vector<double> write_activity_cells(const std::string& dir, const model::Params& p);
// The provenance of a run's experiments.
Provenance run_provenance(const RunSpec& spec);
// Removes what an interrupted run can leave: *.tmp files, and the recordings of experiments
// that have no part (they are rewritten when the experiment runs).
void remove_stale(const std::string& dir, const std::vector<bool>& done);

// Runs the experiments, writing parts as they finish. `stop` is the interrupt flag.
RunOutcome run_experiments(const RunSpec& spec, const std::atomic<bool>& stop);

// The same experiments in memory, on the same workers as run_experiments, with no files and no
// progress line (the Python module's run). `observer(k)`, if given, is experiment k's observer.
// `poll(finished)`, if given, is called on the calling thread about every 50 ms while they run,
// with the experiments finished so far (done or failed); returning false stops them (the outcome
// is then interrupted). A NumericalError fails only its experiment;
// any other exception is rethrown after every worker has stopped.
RunOutcome run_in_memory(const Experiments& e, const std::function<sim::ExperimentObserver*(int)>& observer = {},
                         const std::function<bool(int finished)>& poll = {});

// DIR/trials.csv from the finished experiments (in order) and DIR/failures.csv, into `files`.
void write_trials(io::PendingFiles& files, const std::string& dir, const RunOutcome& o);

}  // namespace revreplay::experiment
