// Phase timing for `otql bench update`: code marks phases with `ScopedPhase p("critic")`;
// a mark costs one thread-local pointer test unless a PhaseTimer is active on the thread.
// Times are exclusive: a nested phase pauses its parent. CPU wall time (on CUDA the work
// is asynchronous, so only totals over synchronized steps are meaningful there).
#pragma once

#include <chrono>
#include <string>
#include <utility>
#include <vector>

namespace otql {

class PhaseTimer {
 public:
  using Clock = std::chrono::steady_clock;
  // Makes this timer the active one of the calling thread while alive.
  PhaseTimer();
  ~PhaseTimer();
  void enter(const char* name);
  void leave();
  void reset();
  // Seconds per phase, in first-seen order; time outside any phase is not counted.
  std::vector<std::pair<std::string, double>> totals() const { return totals_; }
  static PhaseTimer* active();

 private:
  void charge(Clock::time_point now);
  std::vector<std::pair<std::string, double>> totals_;
  std::vector<size_t> stack_;
  Clock::time_point since_;
  PhaseTimer* previous_;
};

class ScopedPhase {
 public:
  explicit ScopedPhase(const char* name) : timer_(PhaseTimer::active()) {
    if (timer_) timer_->enter(name);
  }
  ~ScopedPhase() {
    if (timer_) timer_->leave();
  }
  ScopedPhase(const ScopedPhase&) = delete;
  ScopedPhase& operator=(const ScopedPhase&) = delete;

 private:
  PhaseTimer* timer_;
};

}  // namespace otql
