// VLA post-training (issue 16): any agent of the registry (flow_bc for SFT, otql, …) behind a
// frozen vision-language backbone (otql/nn/vla_backbone.h). The wrapped agent never sees the
// state alone: its "observation" is the backbone's prefix tokens of (frames, instruction,
// normalized state) plus one raw-state token (the normalized state, zero-padded to d), i.e.
// (T + 1)·d values that the action head reads as T + 1 tokens (flow.head.token_dim = d) and
// the critic reads as features + state. Only the wrapped agent's networks train and are saved;
// the backbone is the file, and the checkpoint records its checksum (a checkpoint trained on
// another backbone file is refused).
//   training:   DrQ random shifts of the frames (augment_pad > 0), features recomputed; or,
//               with cache_features (augment_pad = 0), features of each distinct (frames,
//               state) computed once and looked up by a 64-bit hash of their bytes
//   evaluation: no augmentation, the backbone once per action (then flow.nfe Euler steps of
//               the head on the cached prefix keys/values)
#pragma once

#include <memory>
#include <string>
#include <unordered_map>
#include <vector>

#include "agents/agent.h"
#include "otql/core/config.h"
#include "otql/nn/vla_backbone.h"

namespace otql {

struct VLAConfig {
  std::string backbone;      // the backbone file (otql pretrain, or TorchScript); empty: no VLA
  std::string instruction;   // the prompt; empty: the task's own instruction
  int64_t augment_pad = 4;   // DrQ shift in pixels during training (0: off); never at evaluation
  bool cache_features = false;  // cache the backbone's features of each distinct frame (needs augment_pad 0)
  int64_t cache_capacity = 200000;  // cached rows at most (later ones are recomputed)
  template <class V>
  void visit(V& v) {
    v("backbone", backbone, readable_file_or_empty());
    v("instruction", instruction);
    v("augment_pad", augment_pad, at_least(0));
    v("cache_features", cache_features);
    v("cache_capacity", cache_capacity, at_least(0));
  }
};

// (T + 1)·d: the observation size the wrapped agent is built for.
int64_t vla_feature_dim(const VLABackbone& backbone);

class VLAAgent : public Agent {
 public:
  // `ctx`: the task's context (state statistics, device); `inner` was built for
  // vla_feature_dim(*backbone) observations with mean 0 and std 1.
  // `next_features` false: the wrapped agent never reads next_obs (flow_bc), so update() does
  // not run the backbone on the successor frames (next_obs gets obs's features, unused).
  VLAAgent(std::unique_ptr<Agent> inner, std::shared_ptr<const VLABackbone> backbone, const AgentContext& ctx,
           const VLAConfig& cfg, const std::string& instruction, bool next_features = true);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;  // throws: a VLA policy needs the frames
  torch::Tensor act_with_images(const torch::Tensor& obs, const torch::Tensor& images) override;
  // For serving (otql serve): the same from given noise [E, N, D] (N, D: the wrapped agent's
  // act_path().num_samples and chunk width), with row i's instruction as word ids words[i]
  // (encode_instructions; undefined: the run's own instruction for every row).
  torch::Tensor act_with_images_from_noise(const torch::Tensor& obs, const torch::Tensor& images,
                                           const torch::Tensor& noise, const torch::Tensor& words = {});
  // Word ids [E, max_words] of each instruction under the backbone's vocabulary; "" → the run's own.
  torch::Tensor encode_instructions(const std::vector<std::string>& instructions) const;
  int64_t nfe_per_chunk() const override { return inner_->nfe_per_chunk(); }
  torch::nn::Module& model() override { return *module_; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return inner_->optimizers(); }
  Metrics update_macs(int64_t batch) const override { return inner_->update_macs(batch); }

  // The wrapped agent's observation for states obs [B, do] and frames uint8 [B, bytes];
  // `train`: with the configured augmentation (and the cache, when on).
  torch::Tensor features(const torch::Tensor& obs, const torch::Tensor& images, bool train);
  Agent& inner() { return *inner_; }
  const VLABackbone& backbone() const { return *backbone_; }
  const torch::Tensor& words() const { return words_; }
  int64_t cache_size() const { return int64_t(cache_index_.size()); }
  int64_t cache_hits() const { return hits_; }

 private:
  torch::Tensor compute(const torch::Tensor& s, const torch::Tensor& images, bool augment,
                        const torch::Tensor& words = {});
  void check_backbone() const;
  std::unique_ptr<Agent> inner_;
  std::shared_ptr<const VLABackbone> backbone_;
  VLAConfig cfg_;
  torch::Device device_;
  bool next_features_;
  torch::Tensor words_;                        // [1, max_words]
  std::shared_ptr<torch::nn::Module> module_;  // the wrapped model's parts + state statistics + checksum
  torch::Tensor state_mean_, state_std_, checksum_;
  std::unordered_map<uint64_t, int64_t> cache_index_;
  std::vector<float> cache_rows_;
  int64_t hits_ = 0;
};

}  // namespace otql
