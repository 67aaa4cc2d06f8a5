// The pieces of `revreplay run` that another front end of the same study reuses (ros-run,
// src/ros/): its options, the RunSpec they make, the manifest and the closing line.
#pragma once

#include <string>

#include "cli/common.hpp"
#include "experiment/runner.hpp"

namespace revreplay::cli {

// run's options: --out, --trials, --experiments, --seed, --body, the recordings, --quiet,
// --threads, --resume/--force and the model options.
po::options_description run_options();
// The model options, with --body as the shortcut of --set body.model=...
io::ResolvedConfig resolve_run_model(const po::variables_map& vm);
// The RunSpec of the options (InputError on a bad value).
experiment::RunSpec run_spec(const po::variables_map& vm, const io::ResolvedConfig& rc, const ThreadCount& threads);
// The run's description stored in every HDF5 activity file.
std::string activity_attributes(int argc, char** argv, const io::ResolvedConfig& rc, const experiment::RunSpec& spec);

struct RunManifest {
  int argc;
  char** argv;
  const io::ResolvedConfig& rc;
  const experiment::RunSpec& spec;
  const ThreadCount& threads;
  const io::Json& inputs;
  const std::string& started;
  std::string command = "run";
  std::string extra_key = "", extra_json = "";  // one more member of "run" (ros-run: "ros")
};
// DIR/manifest.json's text, sealed (io::seal).
std::string run_manifest(const RunManifest& r, const experiment::RunOutcome& o);
// The closing line on stderr.
void print_outcome(const experiment::RunSpec& spec, const experiment::RunOutcome& o, const char* command);

}  // namespace revreplay::cli
