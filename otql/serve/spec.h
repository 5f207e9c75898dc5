// What a served policy takes and returns (torch-free: the request checks of decode.h use it).
#pragma once

#include <cstdint>
#include <string>
#include <vector>

namespace otql::serve {

struct CameraSpec {
  std::string name;
  int64_t height = 0, width = 0, channels = 3;  // uint8 HWC frames
};

struct PolicySpec {
  int64_t state_dim = 0, action_dim = 0, horizon = 1;
  int64_t num_samples = 1, noise_dim = 0;  // the noise forward() takes: [B, num_samples, noise_dim]
  std::vector<CameraSpec> cameras;         // empty: state-only (every policy `otql export` writes)
  bool instruction = false;                // takes a language instruction
  double control_hz = 0;                   // 0: unknown
  std::vector<float> action_low, action_high;  // action_dim bounds (the task's action space; [-1, 1])
  std::string task, agent, source;
};

}  // namespace otql::serve
