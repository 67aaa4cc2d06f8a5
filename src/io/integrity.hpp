// The bookkeeping that keeps results from being mixed, overwritten or silently wrong:
//   - SHA-256 digests (OpenSSL's libcrypto), of texts and of files, as `sha256sum` prints them;
//   - input files checked to be regular, readable files (not directories or devices);
//   - values quoted in messages shortened and with invisible characters shown (a BOM, a tab);
//   - whether a directory is in use (its lock is held; the directories themselves: output_dir.hpp).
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

// Throws InputError naming `where` if `text` is not UTF-8-like text: UTF-16 or UTF-32 (a
// byte-order mark, or NUL bytes), which would otherwise be echoed back as raw bytes.
void check_text_encoding(const std::string& text, const std::string& where);

// Whether another process holds `dir`'s revreplay lock (a run is writing it).
bool directory_in_use(const std::string& dir);

}  // namespace revreplay::io
