// revreplay animate: an animation (MP4/GIF), one frame (PNG) or the replay raster (PNG) of one
// trial recorded by `revreplay run --record-activity`. The drawing is experiments/animate.py
// (matplotlib), found with data_file() and run with /usr/bin/python3 (or $REVREPLAY_PYTHON) by
// fork + exec, no shell; this command checks its arguments first and returns the script's exit
// code (docs/cli.md).
#include <fcntl.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <iostream>
#include <sstream>

#include "cli/common.hpp"
#include "common/errors.hpp"
#include "common/interrupt.hpp"
#include "common/number.hpp"

namespace revreplay::cli {
namespace {

namespace fs = std::filesystem;

const char* const kUsage =
    "usage: revreplay animate --run DIR [--experiment K] --trial N --out FILE.mp4|FILE.gif\n"
    "                         [--fps 20] [--speed 1] [--from T0] [--to T1] [--dpi 100]\n"
    "       revreplay animate --run DIR [--experiment K] --trial N --frame-png FILE.png --at T [--dpi 100]\n"
    "       revreplay animate --run DIR [--experiment K] --trial N --raster FILE.png [--from T0] [--to T1]\n"
    "\n"
    "Draws one trial of a `revreplay run --record-activity` directory (DIR/activity/exp_<K>.csv or .h5,\n"
    "DIR/manifest.json): the arena, the goal, the robot and its path, the place cells coloured by rate,\n"
    "the action vector, the clocks; the reward period (blue border, \"REWARD\") and the replay window\n"
    "(magenta border, \"REPLAY\") are marked. Times are trial time: s since the trial began (one\n"
    "row interval before its first row).\n"
    "Frames: N = floor((T1 - T0) * fps / speed + 1e-9) + 1, frame k at trial time T0 + k * speed / fps;\n"
    "T0 = --from (0), T1 = --to (the trial's end, and at most that). MP4 needs ffmpeg; GIF uses Pillow.\n"
    "--raster: the place cells along the trial's path (ordered by the path's last pass) against time\n"
    "over the goal visit, the replay window marked; a reverse replay is a descending diagonal.\n"
    "Runs experiments/animate.py with /usr/bin/python3 (override: REVREPLAY_PYTHON=interpreter).";

// The shortest decimal text that reads back to the same double.
std::string number_text(double v) {
  if (std::isfinite(v) && v == std::floor(v) && std::fabs(v) < 1e15) return number_fixed(v, 0);
  std::string text;
  for (int digits = 1; digits <= 17; ++digits) {  // %g's form, in the "C" locale whatever the process's
    text = number_general(v, digits);
    double back = 0;
    if (parse_real(text, back) && back == v) break;
  }
  return text;
}

double finite_in(const po::variables_map& vm, const char* opt, double lo, double hi, bool lo_open) {
  const double v = vm[opt].as<double>();
  if (!std::isfinite(v) || v < lo || (lo_open && v == lo) || v > hi) {
    std::ostringstream os;
    os << "--" << opt << " " << number_text(v) << " is out of range " << (lo_open ? "(" : "[") << number_text(lo) << ", " << number_text(hi)
       << "]";
    throw InputError(os.str());
  }
  return v;
}

std::string suffix_of(const std::string& path) {
  std::string e = fs::path(path).extension().string();
  for (char& c : e) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return e;
}

void check_output(const std::string& opt, const std::string& path, std::initializer_list<const char*> suffixes) {
  const std::string e = suffix_of(path);
  bool ok = false;
  std::string allowed;
  for (const char* s : suffixes) {
    ok = ok || e == s;
    allowed += (allowed.empty() ? "" : " or ") + std::string(s);
  }
  if (!ok) throw InputError("--" + opt + " '" + io::shown(path) + "': the suffix must be " + allowed);
  std::error_code ec;
  const fs::path dir = fs::absolute(fs::path(path), ec).parent_path();
  if (ec || !fs::is_directory(dir, ec))
    throw InputError("--" + opt + " '" + io::shown(path) + "': directory '" + io::shown(dir.string()) + "' does not exist");
}

// Runs argv[0] (a path, or a name looked up in PATH) with argv, waits, returns its exit code
// (128 + signal if it was killed). An interpreter that cannot be executed is reported by errno.
int run_child(const std::vector<std::string>& args, bool from_env, const std::string& output) {
  std::vector<char*> cargv;
  for (const auto& a : args) cargv.push_back(const_cast<char*>(a.c_str()));
  cargv.push_back(nullptr);
  int fds[2];
  if (pipe2(fds, O_CLOEXEC) != 0) throw std::runtime_error(std::string("animate: pipe: ") + std::strerror(errno));
  std::cout.flush();
  std::cerr.flush();
  // While the script runs, a SIGINT, SIGTERM or SIGHUP that reaches this process is passed on to
  // it (common/interrupt.hpp); the script removes its .tmp file and exits 128 + signal, which is
  // then ours. Signals are blocked across fork so that none is lost between fork and set_child.
  sigset_t block, old_mask;
  sigemptyset(&block);
  for (int sig : {SIGINT, SIGTERM, SIGHUP}) sigaddset(&block, sig);
  sigprocmask(SIG_BLOCK, &block, &old_mask);
  const pid_t pid = fork();
  if (pid < 0) {
    const int err = errno;
    sigprocmask(SIG_SETMASK, &old_mask, nullptr);
    close(fds[0]);
    close(fds[1]);
    throw std::runtime_error(std::string("animate: fork: ") + std::strerror(err));
  }
  if (pid == 0) {
    // The child starts with the default actions and the mask it would have had.
    struct sigaction dfl {};
    dfl.sa_handler = SIG_DFL;
    sigemptyset(&dfl.sa_mask);
    for (int sig : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) sigaction(sig, &dfl, nullptr);
    sigprocmask(SIG_SETMASK, &old_mask, nullptr);
    close(fds[0]);
    execvp(cargv[0], cargv.data());
    const int err = errno;
    ssize_t w = write(fds[1], &err, sizeof err);
    (void)w;
    _exit(127);
  }
  interrupt::set_child(pid);
  sigprocmask(SIG_SETMASK, &old_mask, nullptr);
  if (interrupt::flag().load()) kill(pid, interrupt::signal_number() ? interrupt::signal_number() : SIGINT);
  close(fds[1]);
  int err = 0;
  ssize_t got;
  do {
    got = read(fds[0], &err, sizeof err);
  } while (got < 0 && errno == EINTR);
  close(fds[0]);
  int status = 0;
  while (waitpid(pid, &status, 0) < 0) {
    if (errno != EINTR) {
      interrupt::set_child(0);
      throw std::runtime_error(std::string("animate: waitpid: ") + std::strerror(errno));
    }
  }
  interrupt::set_child(0);
  if (got == static_cast<ssize_t>(sizeof err)) {
    const std::string what = "cannot run the Python interpreter '" + io::shown(args[0]) + "'" +
                             (from_env ? " (REVREPLAY_PYTHON)" : "") + ": " + std::strerror(err);
    if (from_env) throw InputError(what);
    throw std::runtime_error(what + "; install python3-matplotlib or set REVREPLAY_PYTHON");
  }
  const int rc = WIFEXITED(status) ? WEXITSTATUS(status) : WIFSIGNALED(status) ? 128 + WTERMSIG(status) : 1;
  if (rc != 0) return rc;
  // Success is the promised file in place, and no signal before this point.
  std::error_code ec;
  if (!fs::is_regular_file(output, ec) || fs::file_size(output, ec) == 0)
    throw std::runtime_error("animate: the script exited 0 but did not write '" + io::shown(output, 200) + "'");
  if (!interrupt::commit()) {
    fs::remove(output, ec);  // the interrupted command leaves nothing
    return interrupt::exit_code();
  }
  return 0;
}

po::options_description animate_options() {
  po::options_description desc("animate options");
  desc.add_options()
      ("run", po::value<std::string>(), "the run directory (written by run --record-activity)")
      ("experiment", po::value<long long>()->default_value(0), "experiment number K (activity/exp_<K>.*)")
      ("trial", po::value<long long>(), "trial number N (1 = the first)")
      ("out", po::value<std::string>(), "write the animation: FILE.mp4 (ffmpeg) or FILE.gif (Pillow)")
      ("frame-png", po::value<std::string>(), "write one frame (at --at) as FILE.png")
      ("raster", po::value<std::string>(), "write the replay raster of the trial's goal visit as FILE.png")
      ("at", po::value<double>(), "trial time of --frame-png (s)")
      ("fps", po::value<double>(), "frames per video second, (0, 120] (default 20)")
      ("speed", po::value<double>(), "simulated seconds per video second, (0, 10000] (default 1)")
      ("from", po::value<double>(), "start of the span, trial time in s (default 0)")
      ("to", po::value<double>(), "end of the span, trial time in s (default: the trial's end)")
      ("dpi", po::value<long long>(), "pixels per inch, [20, 600] (default 100: frames of 800 x 600)");
  return desc;
}

// Exactly one of --out, --frame-png, --raster, with the options that belong to it.
void check_mode(const po::variables_map& vm) {
  int modes = 0;
  std::string mode_names;
  for (const char* m : {"out", "frame-png", "raster"}) {
    if (!vm.count(m)) continue;
    ++modes;
    mode_names += (mode_names.empty() ? "--" : ", --") + std::string(m);
  }
  if (modes != 1)
    throw InputError("give exactly one of --out, --frame-png, --raster" +
                     (modes ? " (got " + mode_names + ")" : std::string()));
  if (vm.count("out")) check_output("out", vm["out"].as<std::string>(), {".mp4", ".gif"});
  if (vm.count("frame-png")) check_output("frame-png", vm["frame-png"].as<std::string>(), {".png"});
  if (vm.count("raster")) check_output("raster", vm["raster"].as<std::string>(), {".png"});
  if (vm.count("frame-png") && !vm.count("at")) throw InputError("--frame-png needs --at T (trial seconds)");
  if (vm.count("at") && !vm.count("frame-png")) throw InputError("--at is for --frame-png");
  if (vm.count("frame-png") && (vm.count("from") || vm.count("to")))
    throw InputError("--from/--to are for --out and --raster (--frame-png takes --at)");
  if (!vm.count("out")) {
    for (const char* o : {"fps", "speed"})
      if (vm.count(o)) throw InputError(std::string("--") + o + " is for --out (an animation)");
  }
}

void check_numbers(const po::variables_map& vm) {
  if (vm.count("fps")) finite_in(vm, "fps", 0, 120, true);
  if (vm.count("speed")) finite_in(vm, "speed", 0, 10000, true);
  if (vm.count("at")) finite_in(vm, "at", 0, 1e9, false);
  double from = 0;
  if (vm.count("from")) from = finite_in(vm, "from", 0, 1e9, false);
  if (vm.count("to")) {
    const double to = finite_in(vm, "to", 0, 1e9, false);
    if (to <= from) throw InputError("--to " + number_text(to) + " must be after --from " + number_text(from));
  }
  if (vm.count("dpi")) {
    const long long d = vm["dpi"].as<long long>();
    if (d < 20 || d > 600) throw InputError("--dpi " + std::to_string(d) + " is out of range [20, 600]");
  }
}

// The run directory holds activity for experiment k.
void check_activity(const std::string& run, long long k) {
  std::error_code ec;
  if (!fs::is_directory(run, ec)) throw InputError("--run: run directory '" + io::shown(run) + "' does not exist");
  const fs::path adir = fs::path(run) / "activity";
  if (!fs::is_directory(adir, ec))
    throw InputError("--run '" + io::shown(run) + "' holds no activity (" + io::shown(adir.string()) +
                     " is missing: run `revreplay run ... --record-activity`)");
  char name[32];
  std::snprintf(name, sizeof name, "exp_%05lld", k);
  if (!fs::is_regular_file(adir / (std::string(name) + ".csv"), ec) &&
      !fs::is_regular_file(adir / (std::string(name) + ".h5"), ec))
    throw InputError("--experiment " + std::to_string(k) + ": no activity for experiment " + std::to_string(k) + " in " +
                     io::shown(adir.string()) + " (no " + name + ".csv or " + name + ".h5)");
}

}  // namespace

int cmd_animate(int argc, char** argv) {
  po::options_description desc = animate_options();
  po::variables_map vm;
  if (!parse(argc, argv, desc, vm, kUsage)) return 0;

  if (!vm.count("run")) throw InputError("--run is required (see --help)");
  if (!vm.count("trial")) throw InputError("--trial is required (see --help)");
  const std::string run = vm["run"].as<std::string>();
  const long long k = vm["experiment"].as<long long>();
  const long long trial = vm["trial"].as<long long>();
  if (k < 0 || k > 99999) throw InputError("--experiment " + std::to_string(k) + " is out of range [0, 99999]");
  if (trial < 1 || trial > 1000000000LL) throw InputError("--trial " + std::to_string(trial) + " is out of range [1, 1e9]");
  check_mode(vm);
  check_numbers(vm);
  check_activity(run, k);

  const std::string script = data_file("experiments/animate.py");
  std::string python = "/usr/bin/python3";
  bool from_env = false;
  if (const char* env = std::getenv("REVREPLAY_PYTHON"); env && *env) {
    python = env;
    from_env = true;
  }
  std::vector<std::string> args{python, script, "--run", run, "--experiment", std::to_string(k), "--trial",
                                std::to_string(trial)};
  // Options as given (the script holds the defaults); numbers in the shortest exact text.
  for (const char* o : {"out", "frame-png", "raster"})
    if (vm.count(o)) args.insert(args.end(), {std::string("--") + o, vm[o].as<std::string>()});
  for (const char* o : {"at", "fps", "speed", "from", "to"}) {
    if (!vm.count(o)) continue;
    args.insert(args.end(), {std::string("--") + o, number_text(vm[o].as<double>())});
  }
  if (vm.count("dpi")) args.insert(args.end(), {"--dpi", std::to_string(vm["dpi"].as<long long>())});
  const std::string output = vm.count("out") ? vm["out"].as<std::string>()
                             : vm.count("frame-png") ? vm["frame-png"].as<std::string>() : vm["raster"].as<std::string>();
  return run_child(args, from_env, output);
}

}  // namespace revreplay::cli
