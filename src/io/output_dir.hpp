// Output directories revreplay owns, and only those (docs/cli.md "Output directories are owned"):
//
//   - a lock (flock on DIR/.revreplay.lock) keeps a second process out while one uses DIR;
//   - every output carries a marker, DIR/.revreplay-output.json (the command that wrote it, the
//     version, an owner id), so that revreplay can tell its own outputs from anything else;
//   - fresh: DIR must be absent or empty;
//   - resume: DIR must be empty or an output of the same command (run, sweep);
//   - force: DIR must be empty or a revreplay output. Everything is checked before anything is
//     deleted - every entry below DIR is a file revreplay writes (by name and place), no lock below
//     is held, no other output is nested in it, no input of the command lies inside it - and then
//     only revreplay's files are deleted;
//   - staged claims (commands that write several files at the end: trace, accuracy,
//     replay-analysis, merge) write into DIR/.revreplay-staging and commit() swaps them in at the
//     commit point (common/interrupt.hpp): a signal at any moment leaves the old contents or the
//     new ones, never a mixture.
#pragma once

#include <string>
#include <vector>

namespace revreplay::io {

struct OutputClaim {
  std::string command;              // the command writing the directory: "run", "sweep", "trace", ...
  std::vector<std::string> inputs;  // files and directories it reads: refused inside a directory it replaces
  bool staged = false;              // outputs go to a staging directory until commit()
  bool resumable = false;           // the command accepts --resume (for messages)
  std::string option = "--out";     // the option naming the directory, for messages
};

// The marker's name, and the staging directory's.
inline constexpr const char* kMarkerName = ".revreplay-output.json";
inline constexpr const char* kStagingName = ".revreplay-staging";

// The command recorded in DIR's marker ("" if DIR has none; for outputs of revreplay before 0.5,
// which had no marker, the "command" of their manifest.json, or "run"/"sweep" from their
// provenance.json).
std::string output_command(const std::string& dir);

class OutputDir {
 public:
  enum class Mode { fresh, resume, force };
  // Creates DIR if needed, takes its lock (InputError if another process holds it), and applies
  // `mode` (InputError, DIR left as it was, if DIR may not be used so). Call it after every other
  // input has been checked: with force, non-staged claims delete here.
  OutputDir(const std::string& dir, Mode mode, OutputClaim claim);
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;

  const std::string& path() const { return dir_; }
  // Where the outputs are written: the staging directory of a staged claim, else path().
  const std::string& out() const { return out_; }
  // The outputs are complete. Staged claims: the commit point (Interrupted if a signal came
  // first; nothing changed), then the replaced directory's revreplay files are removed and the
  // staged ones renamed into place. Others: keep what was written.
  void commit();
  // Keep whatever is there even without commit() (runs whose finished parts must stay).
  void keep_on_failure() { keep_ = true; }

 private:
  std::string dir_, out_;
  OutputClaim claim_;
  Mode mode_;
  int fd_ = -1;
  bool created_ = false, committed_ = false, keep_ = false;
  std::vector<std::string> replace_;  // force: the top-level entries to delete (names)
  void release();                     // drops and removes the lock file
  void write_marker(const std::string& where) const;
};

}  // namespace revreplay::io
