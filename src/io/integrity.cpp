#include "io/integrity.hpp"

#include <fcntl.h>
#include <openssl/evp.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <system_error>

#include "common/errors.hpp"

namespace revreplay::io {
namespace fs = std::filesystem;

namespace {

constexpr const char* kLockName = ".revreplay.lock";

std::string hex(const unsigned char* d, unsigned n) {
  static const char* digits = "0123456789abcdef";
  std::string s;
  for (unsigned i = 0; i < n; ++i) {
    s += digits[d[i] >> 4];
    s += digits[d[i] & 15];
  }
  return s;
}

struct Md {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  Md() {
    if (!ctx || EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr) != 1) throw std::runtime_error("SHA-256 unavailable");
  }
  ~Md() { EVP_MD_CTX_free(ctx); }
  void add(const char* p, std::size_t n) {
    if (EVP_DigestUpdate(ctx, p, n) != 1) throw std::runtime_error("SHA-256 failed");
  }
  std::string done() {
    unsigned char d[EVP_MAX_MD_SIZE];
    unsigned n = 0;
    if (EVP_DigestFinal_ex(ctx, d, &n) != 1) throw std::runtime_error("SHA-256 failed");
    return hex(d, n);
  }
};

}  // namespace

std::string sha256_hex(const std::string& bytes) {
  Md m;
  m.add(bytes.data(), bytes.size());
  return m.done();
}

std::string file_sha256(const std::string& path, const std::string& what) {
  check_input_file(path, what);
  std::ifstream f(path, std::ios::binary);
  if (!f) throw InputError(what + " '" + shown(path, 200) + "' cannot be opened");
  Md m;
  char buf[1 << 16];
  while (f) {
    f.read(buf, sizeof buf);
    if (f.gcount() > 0) m.add(buf, std::size_t(f.gcount()));
  }
  return m.done();
}

void check_input_file(const std::string& path, const std::string& what) {
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) throw InputError(what + " '" + shown(path, 200) + "' cannot be opened (no such file)");
  if (fs::is_directory(st)) throw InputError(what + " '" + shown(path, 200) + "' is a directory, not a file");
  if (!fs::is_regular_file(st))
    throw InputError(what + " '" + shown(path, 200) + "' is not a regular file (a device, a pipe or a socket?)");
  if (::access(path.c_str(), R_OK) != 0) throw InputError(what + " '" + shown(path, 200) + "' cannot be opened (not readable)");
}


bool directory_in_use(const std::string& dir) {
  const std::string lock = dir + "/" + kLockName;
  const int fd = ::open(lock.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool busy = ::flock(fd, LOCK_SH | LOCK_NB) != 0;
  ::close(fd);
  return busy;
}

namespace {

// Opens and locks DIR/.revreplay.lock; -1 if another process holds it (its pid in `who`). The
// file is unlinked by its holder on exit, so a lock taken on a file that has meanwhile been
// unlinked or replaced is dropped and taken again on the file now at the path.
int take_lock(const std::string& lock, std::string& who) {
  for (int attempt = 0; attempt < 100; ++attempt) {
    const int fd = ::open(lock.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
    if (fd < 0) return -2;
    if (::flock(fd, LOCK_EX | LOCK_NB) != 0) {
      char buf[256] = {};
      const ssize_t got = ::pread(fd, buf, sizeof buf - 1, 0);
      ::close(fd);
      who = got > 0 ? std::string(buf, std::size_t(got)) : std::string("another process");
      while (!who.empty() && (who.back() == '\n' || who.back() == ' ')) who.pop_back();
      return -1;
    }
    struct stat held {}, now {};
    if (::fstat(fd, &held) == 0 && ::stat(lock.c_str(), &now) == 0 && held.st_ino == now.st_ino && held.st_dev == now.st_dev)
      return fd;
    ::close(fd);
  }
  return -2;
}

}  // namespace

OutputDir::OutputDir(const std::string& dir, Mode mode, const std::string& option) : dir_(dir) {
  if (dir.empty()) throw InputError(option + " is required");
  std::error_code ec;
  const bool existed = fs::exists(dir, ec);
  if (existed && !fs::is_directory(dir, ec))
    throw InputError(option + " '" + shown(dir, 200) + "' exists and is not a directory");
  if (!existed) {
    fs::create_directories(dir, ec);
    if (ec || !fs::is_directory(dir))
      throw InputError(option + " '" + shown(dir, 200) + "': cannot create directory (" + ec.message() + ")");
    created_ = true;
  }
  const std::string lock = dir + "/" + kLockName;
  std::string who;
  fd_ = take_lock(lock, who);
  if (fd_ == -2) {
    fd_ = -1;
    if (created_) fs::remove(dir, ec);
    throw InputError(option + " '" + shown(dir, 200) + "': directory is not writable (or the disk is full)");
  }
  if (fd_ == -1)
    throw InputError(option + " '" + shown(dir, 200) + "' is in use by another revreplay process (" + shown(who, 120) +
                     "); wait for it to finish or choose another directory");
  bool has_other = false;
  for (const auto& e : fs::directory_iterator(dir, ec))
    if (e.path().filename() != kLockName) has_other = true;
  if (mode == Mode::fresh && has_other) {
    release();  // the directory is left exactly as it was
    throw InputError(option + " '" + shown(dir, 200) +
                     "' is not empty: give --resume to continue the run in it, --force to replace it, or another directory");
  }
  if (mode == Mode::force && has_other) {
    for (const auto& e : fs::directory_iterator(dir, ec))
      if (e.path().filename() != kLockName) fs::remove_all(e.path(), ec);
  }
  if (mode == Mode::resume) keep_ = true;
  // Who holds the lock, for the message a second process gets.
  const std::string me = "pid " + std::to_string(::getpid()) + "\n";
  if (::ftruncate(fd_, 0) == 0) {
    const ssize_t w = ::pwrite(fd_, me.data(), me.size(), 0);
    (void)w;
  }
  // A probe that the directory takes files (a full disk shows here, before any work).
  const std::string probe = dir + "/.revreplay_write_test";
  std::FILE* f = std::fopen(probe.c_str(), "wb");
  bool ok = f && std::fwrite("x", 1, 1, f) == 1;
  if (f) ok = (std::fclose(f) == 0) && ok;
  fs::remove(probe, ec);
  if (!ok) {
    release();
    if (created_) fs::remove_all(dir, ec);
    throw InputError(option + " '" + shown(dir, 200) + "': directory is not writable (or the disk is full)");
  }
}

void OutputDir::release() {
  if (fd_ < 0) return;
  std::error_code ec;
  fs::remove(dir_ + "/" + kLockName, ec);  // unlinked while still held (see take_lock)
  ::close(fd_);
  fd_ = -1;
}

OutputDir::~OutputDir() {
  std::error_code ec;
  const bool discard = !committed_ && !keep_;
  if (discard)
    for (const auto& e : fs::directory_iterator(dir_, ec))
      if (e.path().filename() != kLockName) fs::remove_all(e.path(), ec);
  release();
  if (discard && created_) fs::remove(dir_, ec);
}

}  // namespace revreplay::io
