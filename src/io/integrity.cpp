#include "io/integrity.hpp"

#include <fcntl.h>
#include <openssl/evp.h>
#include <sys/file.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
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


void check_text_encoding(const std::string& text, const std::string& where) {
  auto starts = [&](const char* bom, std::size_t n) { return text.size() >= n && text.compare(0, n, bom, n) == 0; };
  if (starts("\xFF\xFE", 2) || starts("\xFE\xFF", 2))
    throw InputError(where + ": the file is UTF-16 text (it starts with a UTF-16 byte-order mark); save it as UTF-8");
  const std::size_t nul = text.find('\0');
  if (nul != std::string::npos) {
    const long line = 1 + long(std::count(text.begin(), text.begin() + long(nul), '\n'));
    throw InputError(where + ":" + std::to_string(line) + ": the file holds a NUL byte (a binary file, or UTF-16/UTF-32 text?); "
                     "save it as UTF-8 text");
  }
}

bool directory_in_use(const std::string& dir) {
  const std::string lock = dir + "/" + kLockName;
  const int fd = ::open(lock.c_str(), O_RDONLY | O_CLOEXEC);
  if (fd < 0) return false;
  const bool busy = ::flock(fd, LOCK_SH | LOCK_NB) != 0;
  ::close(fd);
  return busy;
}

}  // namespace revreplay::io
