// Preemption-safe runs: while a StopSignals lives, SIGTERM (Slurm's preemption, `kill`) and
// SIGINT (Ctrl-C) only set a flag, which the training loop polls between steps; it then writes
// a final checkpoint and stops with Stopped (exit 128 + signal: 143 for SIGTERM, 130 for
// SIGINT, docs/cli.md). A SIGINT while a stop is pending ends the process at once (the default
// action), so a stuck run can still be interrupted; a repeated SIGTERM is absorbed (Slurm sends
// one to every process of a job, and sweep.sh forwards its own), so the checkpoint is written.
#pragma once

#include <csignal>
#include <stdexcept>
#include <string>

namespace otql {

class StopSignals {
 public:
  StopSignals();   // installs the handlers (nested scopes share them)
  ~StopSignals();  // restores the previous handlers
  StopSignals(const StopSignals&) = delete;
  StopSignals& operator=(const StopSignals&) = delete;
};

// The signal received since the handlers were installed, or 0.
int pending_stop_signal();
// For tests: as if `sig` had arrived (0 clears).
void set_pending_stop_signal(int sig);

// Thrown by a loop that stopped on a signal after saving its state.
struct Stopped : std::runtime_error {
  explicit Stopped(int sig, const std::string& what) : std::runtime_error(what), signal(sig) {}
  int signal;
};

}  // namespace otql
