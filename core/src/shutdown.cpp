// SIGINT / SIGTERM as a flag that long jobs poll between items.
#include "fmp/core/shutdown.h"

#include <signal.h>

#include <atomic>
#include <cstring>

namespace fmp {
namespace {

std::atomic<int> g_signal{0};

extern "C" void onShutdownSignal(int sig) {
  int expected = 0;
  if (!g_signal.compare_exchange_strong(expected, sig)) {
    // The second signal: the user insists. Restore the default action and deliver it again.
    ::signal(sig, SIG_DFL);
    ::raise(sig);
  }
}

std::string signalName(int sig) {
  return sig == SIGINT ? "SIGINT" : sig == SIGTERM ? "SIGTERM" : "signal " + std::to_string(sig);
}

}  // namespace

Interrupted::Interrupted(int signal, const std::string& where)
    : Error("interrupted by " + signalName(signal) + " " + where +
            "; the run is marked interrupted, rerun the command to resume"),
      signal_(signal) {}

void installShutdownHandlers() {
  struct sigaction sa;
  std::memset(&sa, 0, sizeof sa);
  sa.sa_handler = onShutdownSignal;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = 0;  // no SA_RESTART: a blocking poll() returns EINTR and the job looks at the flag
  ::sigaction(SIGINT, &sa, nullptr);
  ::sigaction(SIGTERM, &sa, nullptr);
}

int shutdownSignal() { return g_signal.load(); }

void throwIfShutdown(const std::string& where) {
  if (const int sig = g_signal.load()) throw Interrupted(sig, where);
}

void resetShutdown() { g_signal.store(0); }

}  // namespace fmp
