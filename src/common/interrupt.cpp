#include "common/interrupt.hpp"

#include <signal.h>
#include <unistd.h>

#include <cstdlib>


namespace revreplay::interrupt {
namespace {

enum State : int { kRunning = 0, kStopping = 1, kCommitted = 2 };

std::atomic<int> g_state{kRunning};
std::atomic<bool> g_flag{false};
std::atomic<int> g_signal{0};
std::atomic<pid_t> g_child{0};
std::atomic<bool> g_installed{false};
static_assert(std::atomic<int>::is_always_lock_free && std::atomic<bool>::is_always_lock_free);

extern "C" void on_signal(int sig) {
  const pid_t child = g_child.load();
  if (child > 0) ::kill(child, sig);
  int expected = kRunning;
  if (g_state.compare_exchange_strong(expected, kStopping)) {
    g_signal.store(sig);
    g_flag.store(true);
    return;
  }
  if (expected == kCommitted) return;  // the outputs are complete: finish the renames
  std::_Exit(128 + sig);               // a second signal: leave now
}

}  // namespace

void install() {
  static const bool done = [] {
    struct sigaction sa {};
    sa.sa_handler = on_signal;
    sigemptyset(&sa.sa_mask);
    for (int s : {SIGINT, SIGTERM, SIGHUP}) sigaction(s, &sa, nullptr);
    struct sigaction ign {};
    ign.sa_handler = SIG_IGN;
    sigemptyset(&ign.sa_mask);
    sigaction(SIGPIPE, &ign, nullptr);
    g_installed.store(true);
    return true;
  }();
  (void)done;
}

const std::atomic<bool>& flag() { return g_flag; }
int signal_number() { return g_signal.load(); }
int exit_code() { return 128 + (g_signal.load() ? g_signal.load() : SIGINT); }

Interrupted interrupted() { return Interrupted(g_signal.load() ? g_signal.load() : SIGINT); }

void throw_if_set() {
  if (g_flag.load()) throw interrupted();
}

bool commit() {
  if (!g_installed.load()) return !g_flag.load();  // no handlers (a library caller): nothing to decide
  int expected = kRunning;
  if (g_state.compare_exchange_strong(expected, kCommitted)) return true;
  return expected == kCommitted;
}

bool committed() { return g_state.load() == kCommitted; }

void set_child(pid_t pid) { g_child.store(pid); }

}  // namespace revreplay::interrupt
