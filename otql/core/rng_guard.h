// Keeps the CPU random stream as it was across a scope that draws from it (building an agent
// initializes its networks; export's self-check reseeds): a run that validates its config,
// exports or copies its policy draws the same numbers afterwards as one that does not.
#pragma once

#include <ATen/Context.h>

#include <mutex>

namespace otql {

class KeepCpuRng {
 public:
  KeepCpuRng() : gen_(at::globalContext().defaultGenerator(at::kCPU)) {
    std::lock_guard<std::mutex> lock(gen_.mutex());
    state_ = gen_.get_state();
  }
  ~KeepCpuRng() {
    std::lock_guard<std::mutex> lock(gen_.mutex());
    gen_.set_state(state_);
  }
  KeepCpuRng(const KeepCpuRng&) = delete;
  KeepCpuRng& operator=(const KeepCpuRng&) = delete;

 private:
  at::Generator gen_;
  at::Tensor state_;
};

}  // namespace otql
