// One replay buffer for offline data and online transitions, sampled in action chunks as in
// Q-chunking. Each transition is stored once in contiguous arrays; chunks are gathered at
// sampling time.
//
// A chunk starting at t covers steps t..t+H−1 of one episode. If the episode ends at t+k
// (k < H−1: terminal, time limit, or the end of what has been written), steps after k are
// masked and nothing leaks across the boundary:
//   actions   a_{t:t+H}, steps after k repeat a_{t+k} (and are masked)
//   reward    R = Σ_{i≤k} γ^i r_{t+i}
//   next_obs  s_{t+k+1} (the last valid successor state)
//   discount  γ^{k+1} (γ^H for a full chunk)
//   bootstrap 0 if the chunk hit a terminal (success), else 1 (time limits bootstrap)
//   valid     [H] 1 for i ≤ k
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <vector>

#include "otql/data/dataset.h"

namespace otql {

struct ChunkBatch {
  torch::Tensor obs;        // [B, do]
  torch::Tensor actions;    // [B, H·da]
  torch::Tensor reward;     // [B]
  torch::Tensor next_obs;   // [B, do]
  torch::Tensor discount;   // [B]
  torch::Tensor bootstrap;  // [B]
  torch::Tensor valid;      // [B, H]
  torch::Tensor is_online;  // [B] bool
  // Pixel runs only (undefined otherwise): uint8 [B, image_bytes], the frames of obs and of
  // next_obs (cameras one after the other, each S×S×3 row-major), never converted to float here.
  torch::Tensor images, next_images;
};

struct ReplayBufferOptions {
  int64_t horizon = 1;            // H
  double gamma = 0.99;
  int64_t online_capacity = 1000000;
  double offline_ratio = 0.5;     // share of each batch from the offline part (when both exist)
  int64_t image_bytes = 0;        // uint8 frames per observation (pixel runs); 0: state only
  // Stores r' = -1 if r < 0 else 0 (qc's and qam's `--sparse` flag, which they set for scene
  // and puzzle-3x3: reward only for solving the whole task, not per subtask).
  bool sparse_reward = false;
};

class ReplayBuffer {
 public:
  ReplayBuffer(int64_t obs_dim, int64_t act_dim, ReplayBufferOptions opt);

  // Appends to the fixed offline part (with image_bytes > 0 the dataset's frames too: its
  // cameras × S×S×3 must equal image_bytes).
  void add_offline(const TransitionData& d);
  // Online transitions go to a ring of `online_capacity`; `end` marks the last step of an
  // episode (terminal or time limit). `image`/`next_image`: image_bytes each (pixel runs).
  void add_online(const float* obs, const float* act, float reward, const float* next_obs, bool terminal, bool end,
                  const uint8_t* image = nullptr, const uint8_t* next_image = nullptr);

  int64_t offline_size() const { return n_off_; }
  int64_t online_size() const { return n_on_; }
  int64_t bytes_per_transition() const;

  // Samples `batch` chunk starts uniformly (offline/online split by offline_ratio), using
  // torch's generator (seeded by the runtime) so runs are reproducible.
  ChunkBatch sample(int64_t batch, const torch::Device& device = torch::kCPU) const;
  // The chunk starting at a given flat index (offline: [0, offline_size), online after it).
  // `image`/`next_image` (pixel runs): image_bytes each, the frames of obs and next_obs.
  void gather(int64_t index, float* obs, float* actions, float& reward, float* next_obs, float& discount,
              float& bootstrap, float* valid, uint8_t* image = nullptr, uint8_t* next_image = nullptr) const;
  int64_t image_bytes() const { return opt_.image_bytes; }

  // The online part and its ring position, for checkpoints (a resumed run continues with
  // the same buffer). load_online throws std::invalid_argument if the archive does not fit.
  void save_online(torch::serialize::OutputArchive& out) const;
  void load_online(torch::serialize::InputArchive& in);

  // The online part, oldest first, as a dataset (episode_ends from the stored episode ends,
  // timeouts where an episode ended without a terminal; frames split per camera of
  // image_size): what the `rounds` mode writes with runner.rounds.save_rollouts. No qpos/qvel
  // are recorded online: they are written as one zero column each (documented).
  TransitionData online_data(int64_t image_size, const std::vector<std::string>& cameras) const;

  // Mean and std (floored at 0.01: see kMinStd) of observations and actions over the offline data.
  void offline_stats(std::vector<float>& obs_mean, std::vector<float>& obs_std, std::vector<float>& act_mean,
                     std::vector<float>& act_std) const;

 private:
  float stored_reward(float r) const { return opt_.sparse_reward ? (r < 0 ? -1.0f : 0.0f) : r; }
  struct Part {
    std::vector<float> obs, act, rew, next_obs;
    std::vector<uint8_t> terminal, end;
    std::vector<uint8_t> img, next_img;  // image_bytes per transition (pixel runs)
  };
  int64_t do_, da_;
  ReplayBufferOptions opt_;
  Part off_, on_;
  int64_t n_off_ = 0, n_on_ = 0, head_ = 0;  // head_: next online slot
};

}  // namespace otql
