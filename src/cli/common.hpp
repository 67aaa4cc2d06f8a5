// Options shared by the simulation subcommands and their resolution into one validated
// parameter set: --preset, --set key=value (repeatable) and named shortcuts that map onto
// parameter keys (--tau-e -> learn.tau_e, ...). Shortcuts are applied after --set.
#pragma once

#include <boost/program_options.hpp>
#include <cstdint>
#include <string>
#include <vector>

#include <atomic>
#include <memory>

#include "common/threads.hpp"
#include "io/config.hpp"
#include "io/integrity.hpp"
#include "io/manifest.hpp"
#include "io/output_dir.hpp"
#include "model/params.hpp"
#include "sim/trace.hpp"

namespace revreplay::cli {

namespace po = boost::program_options;

struct Command {
  const char* name;
  const char* summary;
  int (*run)(int argc, char** argv);
};

// Adds --preset, --set, --config and the named parameter shortcuts to `desc`.
void add_model_options(po::options_description& desc);
// Resolves the preset and overrides from parsed options (InputError on anything invalid).
io::ResolvedConfig resolve_model(const po::variables_map& vm);
// Parse argv (after the subcommand name) against desc; --help prints usage and returns false.
bool parse(int argc, char** argv, const po::options_description& desc, po::variables_map& vm,
           const char* usage, const po::positional_options_description* pos = nullptr);
// The command line as one string, for the manifest; the argv list and working directory
// (what `revreplay rerun` repeats).
std::string command_line(int argc, char** argv);
std::vector<std::string> argv_list(int argc, char** argv);
// The command as parse() read it: "revreplay", the subcommand, every option by its full name as
// `--name=value` (or `--flag`), positional arguments last. What `rerun` executes.
const std::vector<std::string>& normalised_argv();
std::string current_dir();
// The head of every command's manifest: tool, command, how it was called, where, when (omitted
// when `started` is empty) and which build.
io::Json manifest_head(const std::string& command, int argc, char** argv, const std::string& started = "");
// --seed (a string option, default "1"): a whole number in [0, 2^63 - 1], refused otherwise (no
// wrap-around of "-1", no sign, spaces or exponent): InputError naming the option.
std::uint64_t seed_option(const po::variables_map& vm);
// Adds --threads N (default: common/threads.hpp default_threads()).
void add_threads_option(po::options_description& desc);
// --threads, range-checked ([1, 1024]); `source` is "--threads" when given.
ThreadCount threads_option(const po::variables_map& vm);
// A file shipped with revreplay (presets, validation trajectories, scripts), by its path inside
// the source tree: looked up in $REVREPLAY_DATA, then in <bin>/../share/revreplay (an installed
// copy), then in the source tree this binary was built from. InputError if none has it.
std::string data_file(const std::string& relative);
// Adds --force (and, if `resumable`, --resume) to desc.
void add_output_options(po::options_description& desc, bool resumable);
// Claims --out for `claim` (io/output_dir.hpp): created if absent, locked against a second process,
// refused if not empty unless --resume (claim.resumable) or --force (a revreplay output, replaced).
// Call it after every other input is checked; call commit() when the outputs are done.
std::unique_ptr<io::OutputDir> claim_output(const po::variables_map& vm, io::OutputClaim claim);
// SIGINT/SIGTERM/SIGHUP set a flag that long loops poll (common/interrupt.hpp, installed by main);
// throws Interrupted if it is set.
const std::atomic<bool>& interrupt_flag();
void throw_if_interrupted();
// The SHA-256 of every input file named by the model options (a preset path, --config files):
// key -> "path", key + "_sha256" -> digest, for the manifest.
void add_model_input_digests(const po::variables_map& vm, io::Json& inputs);
// The input files named by the model options (a preset path, --config files): refused inside a
// directory that --force replaces.
std::vector<std::string> model_input_paths(const po::variables_map& vm);
std::vector<double> parse_number_list(const std::string& text, const std::string& option,
                                      std::vector<std::string>* tokens = nullptr);

// What `rerun` needs from a manifest.json: the argv (a repeatable command), the working
// directory, and every input file with its recorded SHA-256. InputError naming `where` if the
// text is not such a manifest.
struct RerunManifest {
  std::vector<std::string> argv;
  std::string cwd;
  std::vector<std::pair<std::string, std::string>> inputs;  // path, sha256
  std::string version, git_revision;                        // the build that wrote it
};
RerunManifest parse_rerun_manifest(const std::string& text, const std::string& where);

// trace --bag: the pose topic of a rosbag (geometry_msgs/Pose2D at the bag's times, or
// nav_msgs/Odometry at its stamps) as trajectory rows, t from the first message, the reward from
// `reward_topic` (std_msgs/UInt8, nonzero = the goal) or, if "", the task's goal test on the pose.
// Defined in src/ros/bag.cpp, in a build with ROS (REVREPLAY_HAVE_ROS).
struct BagTrajectory {
  std::vector<sim::TrajectoryRow> rows;
  std::string csv;        // the same rows as trace --trajectory's CSV
  std::string pose_type;  // the pose topic's message type
  long messages = 0, dropped = 0;  // pose messages read; dropped: not after the previous row's time
};
BagTrajectory read_bag_trajectory(const std::string& path, const std::string& pose_topic, const std::string& reward_topic,
                                  const model::Params& p);

int cmd_trace(int argc, char** argv);
int cmd_run(int argc, char** argv);
int cmd_sweep(int argc, char** argv);
int cmd_merge(int argc, char** argv);
int cmd_accuracy(int argc, char** argv);
int cmd_rerun(int argc, char** argv);
int cmd_replay_analysis(int argc, char** argv);
int cmd_params(int argc, char** argv);
int cmd_animate(int argc, char** argv);

}  // namespace revreplay::cli

// The ros room's commands (src/ros/, built with ROS: REVREPLAY_HAVE_ROS), listed by cli/main.cpp.
namespace revreplay::roslink {
int cmd_ros_robot(int argc, char** argv);
int cmd_ros_run(int argc, char** argv);

}  // namespace revreplay::roslink
