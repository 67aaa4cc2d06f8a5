// Interrupts for the command line: SIGINT, SIGTERM and SIGHUP set one stop flag that every long
// loop polls (a second one leaves at once, exit 128 + signal); SIGPIPE is ignored, so a closed
// stderr or stdout (`revreplay run ... 2>&1 | head`) turns into failed writes, not a dead run.
//
// A command that writes files ends at a commit point: commit() decides, once, between "a signal
// came first" (false: the command reports the interruption, 128 + signal) and "the outputs are
// complete" (true: every later signal is ignored while the last renames finish, and the command
// exits 0). Whichever comes first wins, atomically, so a signal at any moment leaves either the
// interrupted state or the complete one, never a complete directory with an exit code that says
// otherwise. A child process registered with set_child() receives the same signal.
#pragma once

#include <sys/types.h>

#include <atomic>

#include "common/errors.hpp"

namespace revreplay::interrupt {

// Installs the handlers (idempotent; the Python module does not call it: Python owns its signals).
void install();
// Set by the first signal (or by request()).
const std::atomic<bool>& flag();
// The signal received (0 if none).
int signal_number();
// 128 + the signal (130 if the flag was set without one).
int exit_code();
// Throws Interrupted if the flag is set.
void throw_if_set();
// The exception for the signal received (SIGINT if a stop flag was set without one).
Interrupted interrupted();
// The commit point (see above): true if no signal was received before it; then later signals are ignored.
bool commit();
// Whether commit() has succeeded.
bool committed();
// A child process to forward signals to (0: none).
void set_child(pid_t pid);

}  // namespace revreplay::interrupt
