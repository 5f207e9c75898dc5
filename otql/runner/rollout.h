// Policy rollouts on the vectorized envs: evaluation, episode collection (rounds mode) and
// the continuous collector of the online modes. Every observation batch goes through the
// agent in one call; the envs step in parallel on worker threads (envs/vec_env.h).
//
// Transitions reach the replay buffer one whole episode at a time (in env order), so that
// each episode is contiguous in the buffer's ring even when E envs collect at once — the
// chunk sampler relies on that (otql/replay_buffer.h).
#pragma once

#include <torch/torch.h>

#include "agents/agent.h"
#include "envs/vec_env.h"
#include "otql/data/replay_buffer.h"

namespace otql {

// The generators a run draws from: the CPU's (buffer sampling) and the device's (networks).
std::vector<c10::Device> random_devices(const torch::Device& device);

struct EvalResult {
  double success_rate = 0, mean_return = 0, mean_length = 0, nfe_per_action = 0, ms_per_chunk = 0;
  int64_t unstable = 0;
  // Mean over episodes of the task's progress (Env::progress_from_obs) at the episode's end, 1
  // for an episode that succeeded at any step. NaN in rows read from checkpoints written before
  // it existed.
  double mean_progress = 0;
};

struct RolloutOptions {
  int64_t episodes = 20;
  int64_t num_envs = 0;   // envs stepped at once; 0: one per episode
  int64_t horizon = 1;    // H
  uint64_t seed = 0;      // episode e starts from seed·100003 + e
  int threads = 1;        // env worker threads
  PixelSpec pixels;       // pixel runs: frames go to the agent (Agent::act_with_images) and the buffer
};

// Runs `episodes` full episodes (return undiscounted). With `record`, their transitions are
// added to the buffer. Uses the agent's (torch's) random stream as is.
EvalResult rollout_episodes(Agent& agent, const std::string& task, const RolloutOptions& opt,
                            const torch::Device& device, ReplayBuffer* record = nullptr);

// Evaluation: rollout_episodes on a private random stream seeded from opt.seed, so a
// checkpoint evaluates to the same figures in training and in `otql eval`, and evaluating
// leaves the training run's random stream untouched.
EvalResult evaluate(Agent& agent, const std::string& task, const RolloutOptions& opt, const torch::Device& device);

// Online collection: E envs that keep running episodes; each call executes one action chunk
// in every env. Its whole state (env states, unfinished episodes) goes into checkpoints.
class Collector {
 public:
  Collector(const std::string& task, int64_t num_envs, int threads, uint64_t seed, const PixelSpec& pixels = {});

  struct Stats {
    int64_t steps = 0, chunks = 0, episodes = 0, successes = 0;
  };
  // `uniform`: actions drawn uniformly in [−1, 1] instead of the agent's (online.warmup_policy).
  Stats collect_chunk(Agent& agent, int64_t horizon, ReplayBuffer& buffer, const torch::Device& device,
                      bool uniform = false);

  void save(torch::serialize::OutputArchive& out) const;
  void load(torch::serialize::InputArchive& in);

 private:
  void start_episode(int64_t e);
  VecEnv vec_;
  uint64_t seed_;
  int64_t next_episode_ = 0;
  std::vector<float> obs_;
  std::vector<char> success_;
  std::vector<Trace> episode_;  // the unfinished episode of each env
  std::vector<ChunkResult> results_;
  std::vector<Trace> chunk_;
};

// Appends a finished episode to the online part of the buffer.
void add_episode(ReplayBuffer& buffer, const Trace& episode);

}  // namespace otql
