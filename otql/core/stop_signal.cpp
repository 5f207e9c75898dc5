#include "otql/core/stop_signal.h"

#include <atomic>

namespace otql {

namespace {
volatile std::sig_atomic_t g_pending = 0;
std::atomic<int> g_depth{0};
struct sigaction g_old_term, g_old_int;

void on_stop(int sig) {
  // A second Ctrl-C means "now": the default action. A repeated SIGTERM does not (Slurm signals
  // every process of a job, and sweep.sh's shell passes its own on), so it waits for the checkpoint.
  if (g_pending != 0 && sig == SIGINT) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  if (g_pending == 0) g_pending = sig;
}
}  // namespace

StopSignals::StopSignals() {
  if (g_depth++ > 0) return;
  g_pending = 0;
  struct sigaction sa {};
  sa.sa_handler = on_stop;
  sigemptyset(&sa.sa_mask);
  sa.sa_flags = SA_RESTART;
  sigaction(SIGTERM, &sa, &g_old_term);
  sigaction(SIGINT, &sa, &g_old_int);
}

StopSignals::~StopSignals() {
  if (--g_depth > 0) return;
  sigaction(SIGTERM, &g_old_term, nullptr);
  sigaction(SIGINT, &g_old_int, nullptr);
}

int pending_stop_signal() { return int(g_pending); }
void set_pending_stop_signal(int sig) { g_pending = sig; }

}  // namespace otql
