#include "otql/core/profile.h"

namespace otql {

namespace {
thread_local PhaseTimer* t_active = nullptr;
}

PhaseTimer::PhaseTimer() : previous_(t_active) { t_active = this; }
PhaseTimer::~PhaseTimer() { t_active = previous_; }
PhaseTimer* PhaseTimer::active() { return t_active; }

void PhaseTimer::charge(Clock::time_point now) {
  if (!stack_.empty()) totals_[stack_.back()].second += std::chrono::duration<double>(now - since_).count();
  since_ = now;
}

void PhaseTimer::enter(const char* name) {
  charge(Clock::now());
  size_t k = 0;
  while (k < totals_.size() && totals_[k].first != name) ++k;
  if (k == totals_.size()) totals_.push_back({name, 0.0});
  stack_.push_back(k);
}

void PhaseTimer::leave() {
  charge(Clock::now());
  if (!stack_.empty()) stack_.pop_back();
}

void PhaseTimer::reset() {
  for (auto& kv : totals_) kv.second = 0;
  stack_.clear();
}

}  // namespace otql
