// Error types shared by every layer. InputError: bad user input (exit code 2, nothing written).
// NumericalError: the integration failed or produced a non-finite value (exit code 3).
// Interrupted: a SIGINT/SIGTERM stopped a command that has nothing partial to keep (exit 128 +
// the signal).
#pragma once

#include <stdexcept>
#include <string>

namespace revreplay {

struct InputError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

struct NumericalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A value for an error message: control characters, a BOM and non-breaking spaces written as
// escapes (\t, \r, \uFEFF, \x01), and anything longer than `max` bytes cut with an ellipsis and
// its length.
std::string shown(const std::string& value, std::size_t max = 60);

struct Interrupted : std::runtime_error {
  int signal;
  explicit Interrupted(int sig) : std::runtime_error("interrupted"), signal(sig) {}
};

}  // namespace revreplay
