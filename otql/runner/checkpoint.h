// Checkpoints of a training run, written atomically into <run>/checkpoints/ with
// checkpoints/last naming the newest. One file holds everything a resumed run needs to
// continue exactly where the killed one stopped: networks and normalization buffers,
// optimizers, the torch random stream, the runner's counters and log accumulators, the
// online part of the replay buffer and the collector's envs with their unfinished episodes.
#pragma once

#include <optional>
#include <string>

#include "agents/agent.h"
#include "otql/runner/rollout.h"

namespace otql {

struct EvalRow {
  int64_t step = -1, env_steps = 0, episodes = 0;
  EvalResult r;
};

// The runner's own state between gradient steps.
struct TrainState {
  int64_t step = 0;       // gradient steps done
  int64_t env_steps = 0;  // online environment steps taken
  int64_t episodes = 0;   // online episodes finished (collected)
  int64_t train_successes = 0;
  double wall_s = 0;      // run time before this segment
  Metrics acc;            // metrics summed since the last log row
  int64_t acc_n = 0;
  std::optional<EvalRow> best, last;
};

// Writes `path` atomically (temp + rename). buffer and collector may be null.
void save_checkpoint(const std::string& path, Agent& agent, const TrainState* state = nullptr,
                     const ReplayBuffer* buffer = nullptr, const Collector* collector = nullptr,
                     const torch::Device& device = torch::kCPU);
// Restores what save_checkpoint wrote; parts passed as null are skipped. Throws
// std::invalid_argument naming the file if it cannot be read or does not fit.
void load_checkpoint(const std::string& path, Agent& agent, TrainState* state = nullptr,
                     ReplayBuffer* buffer = nullptr, Collector* collector = nullptr,
                     const torch::Device& device = torch::kCPU);

// The checkpoint file named by <run>/checkpoints/last; throws if there is none.
std::string last_checkpoint(const std::string& run_dir);

}  // namespace otql
