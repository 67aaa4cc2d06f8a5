// The bookkeeping that keeps results from being mixed, overwritten or silently wrong:
//   - SHA-256 digests (OpenSSL's libcrypto), of texts and of files, as `sha256sum` prints them;
//   - input files checked to be regular, readable files (not directories or devices);
//   - values quoted in messages shortened and with invisible characters shown (a BOM, a tab);
//   - output directories owned: a lock (flock on DIR/.revreplay.lock, removed on exit) keeps a
//     second process out while one uses the directory, and a directory with anything in it is
//     refused unless resumed or forced.
#pragma once

#include <string>

#include "common/errors.hpp"

namespace revreplay::io {

std::string sha256_hex(const std::string& bytes);
// The digest of a file's bytes; InputError naming `what` if it cannot be read.
std::string file_sha256(const std::string& path, const std::string& what = "file");

// Throws InputError unless `path` names a readable regular file (or a symlink to one).
void check_input_file(const std::string& path, const std::string& what);

using revreplay::shown;  // common/errors.hpp

// Whether another process holds `dir`'s revreplay lock (a run is writing it).
bool directory_in_use(const std::string& dir);

// An output directory this process owns until destroyed.
class OutputDir {
 public:
  enum class Mode {
    fresh,   // must be absent or empty (the lock file aside)
    resume,  // may hold an earlier run's files (the caller checks they belong)
    force,   // its contents are removed first
  };
  // Creates the directory if needed, takes its lock (exit 2 if another process holds it) and
  // applies `mode`. `option` names the command-line option in messages ("--out").
  OutputDir(const std::string& dir, Mode mode, const std::string& option = "--out");
  ~OutputDir();
  OutputDir(const OutputDir&) = delete;
  OutputDir& operator=(const OutputDir&) = delete;
  const std::string& path() const { return dir_; }
  // What this run wrote is complete: keep it. Without commit(), a fresh or forced directory is
  // emptied again when the OutputDir is destroyed (an error or an interrupt), and removed if
  // this process created it.
  void commit() { committed_ = true; }
  // Keep whatever is there even without commit() (runs whose finished parts must stay).
  void keep_on_failure() { keep_ = true; }

 private:
  std::string dir_;
  int fd_ = -1;
  bool created_ = false, committed_ = false, keep_ = false;
  void release();  // drops and removes the lock file
};

}  // namespace revreplay::io
