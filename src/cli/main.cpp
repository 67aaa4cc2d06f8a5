// revreplay: hippocampal reverse replay for reinforcement learning (Whelan, Prescott & Vasilaki),
// headless. One small file per subcommand in src/cli/.
//
// Exit codes: 0 success, 1 other failure (I/O), 2 bad input (nothing written), 3 numerical
// failure (integration error or non-finite state), 4 merge with items missing, 128 + signal when
// interrupted (docs/cli.md).
#include <cstring>
#include <iostream>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "version.hpp"

namespace {

using revreplay::cli::Command;

const Command kCommands[] = {
    {"trace", "drive the network along a prescribed trajectory", revreplay::cli::cmd_trace},
    {"run", "the closed-loop task: experiments x trials", revreplay::cli::cmd_run},
    {"sweep", "grids of conditions x experiments (shards, resume)", revreplay::cli::cmd_sweep},
    {"merge", "combine the shard directories of a sweep", revreplay::cli::cmd_merge},
    {"accuracy", "integration error: CVODE and Euler against a converged reference", revreplay::cli::cmd_accuracy},
    {"replay-analysis", "replay sequences: order, speed, compression, timing", revreplay::cli::cmd_replay_analysis},
    {"rerun", "repeat a run from its manifest.json", revreplay::cli::cmd_rerun},
    {"params", "list the parameters, or print a preset as .ini", revreplay::cli::cmd_params},
    {"animate", "animate a trial of run --record-activity (MP4/GIF, frame, replay raster)", revreplay::cli::cmd_animate},
#ifdef REVREPLAY_HAVE_ROS  // src/ros/ (docs/ros.md)
    {"ros-robot", "serve the arena and robot as a ROS robot (lockstep, rate, real time)", revreplay::roslink::cmd_ros_robot},
    {"ros-run", "the closed-loop task on a ROS robot (same outputs as run)", revreplay::roslink::cmd_ros_run},
#endif
};

int usage(std::ostream& os) {
  os << "revreplay " << revreplay::kVersion << " (" << revreplay::kGitRevision << ")\n"
     << "usage: revreplay <command> [options]   (revreplay <command> --help)\n\ncommands:\n";
  for (const auto& c : kCommands) os << "  " << c.name << std::string(18 - std::strlen(c.name), ' ') << c.summary << "\n";
  os << "  version           print the version\n";
  return 2;
}

}  // namespace

int main(int argc, char** argv) {
  // From the first instruction: a signal at any moment is handled (SIGPIPE is ignored).
  revreplay::interrupt::install();
  if (argc < 2) return usage(std::cerr);
  const std::string name = argv[1];
  if (name == "--help" || name == "-h" || name == "help") {
    usage(std::cout);
    return 0;
  }
  if (name == "version" || name == "--version") {
    std::cout << "revreplay " << revreplay::kVersion << " " << revreplay::kGitRevision << "\n";
    return 0;
  }
  for (const auto& c : kCommands) {
    if (name != c.name) continue;
    try {
      const int rc = c.run(argc - 1, argv + 1);
      // A signal that came before the command's commit point is reported, whatever it returned.
      if (rc == 0 && revreplay::interrupt::flag().load() && !revreplay::interrupt::committed()) {
        std::cerr << "revreplay " << name << ": interrupted (signal " << revreplay::interrupt::signal_number() << ")\n";
        return revreplay::interrupt::exit_code();
      }
      return rc;
    } catch (const revreplay::InputError& e) {
      std::cerr << "revreplay " << name << ": error: " << e.what() << "\n";
      return 2;
    } catch (const revreplay::NumericalError& e) {
      std::cerr << "revreplay " << name << ": numerical failure: " << e.what() << " (nothing was written)\n";
      return 3;
    } catch (const revreplay::Interrupted& e) {
      std::cerr << "revreplay " << name << ": interrupted (signal " << e.signal << "); nothing was written\n";
      return 128 + e.signal;
    } catch (const std::exception& e) {
      std::cerr << "revreplay " << name << ": failure: " << e.what() << "\n";
      return 1;
    }
  }
  std::cerr << "revreplay: unknown command '" << name << "'\n";
  return usage(std::cerr);
}
