// Navigate-style data for the point mazes (OGBench "navigate"): a noisy BFS oracle walks to a
// random free cell, draws a new one on arrival, and episodes end only on the time limit.
#pragma once

#include <cstdint>
#include <string>

#include "otql/data/dataset.h"

namespace otql::pointmaze {

struct NavigateOptions {
  int episodes = 1000;
  int episode_steps = 1000;
  double noise = 0.5;  // Gaussian action noise σ (actions clipped to [−1, 1])
  uint64_t seed = 0;
};

// The task only picks the maze; rewards/terminals are left 0 and relabelled at load time.
TransitionData collect_navigate(const std::string& task, const NavigateOptions& opt);

}  // namespace otql::pointmaze
