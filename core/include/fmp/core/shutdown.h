// Clean shutdown on SIGINT / SIGTERM: the signal only sets a flag; long jobs look at it between
// items, abandon what they have not committed, mark their run `interrupted` and the command exits
// with 128 + the signal's number, so a later run resumes.
#pragma once

#include <string>

#include "fmp/core/error.h"

namespace fmp {

/// Thrown by a job that stopped for a shutdown signal; what() says where it stopped.
class Interrupted : public Error {
 public:
  Interrupted(int signal, const std::string& where);
  int signal() const { return signal_; }

 private:
  int signal_;
};

/// Installs the SIGINT and SIGTERM handlers (once; a second signal of either kind ends the
/// process at once, as the default action would).
void installShutdownHandlers();

/// The signal received (SIGINT or SIGTERM), or 0.
int shutdownSignal();

/// Throws Interrupted naming `where` when a shutdown signal has arrived.
void throwIfShutdown(const std::string& where);

/// For tests: forget a received signal.
void resetShutdown();

}  // namespace fmp
