// ReBRAC (qam agents/rebrac.py at f93efd2), a deterministic
// tanh actor π(s) with a critic ensemble, as qam runs it:
//   1. critic:  a′ = clip(tanh(π̄(s′)) + clip(σ_a·ε, ±c), −1, 1), the chunked pessimistic target
//               (rebrac.py:24-54)
//   2. actor:   q = (mean − ρ·std)_k Q_k(s, tanh(π(s))), λ = sg(1 / mean_b |q|),
//               L = −mean_b λ·q + α·mean_b Σ_d (tanh(π(s)) − a)²·valid[..., −1] (rebrac.py:56-86),
//               every step (qam's second `update` trains it every step, rebrac.py:146-148)
//   3. targets: Q̄ and π̄ ← EMA every actor_freq steps (rebrac.py:133-144)
// Inference: clip(tanh(π(s)) + clip(σ_a·ε, ±c), −1, 1): qam adds the noise at evaluation too
// (rebrac.py:155-169). The actor's last layer starts at 0.01 × its default initialization
// (qam: variance scaling 0.01, fan_avg, uniform; a deviation in the distribution only).
#pragma once

#include "agents/actor_critic.h"
#include "otql/nn/mlp.h"

namespace otql {

struct ReBRACConfig {
  std::vector<int64_t> actor_hidden{256, 256, 256, 256};  // qam: 4×512, no LayerNorm (rebrac.py:233-234)
  bool actor_layer_norm = false;
  CriticConfig critic;
  double alpha_actor = 0.0;     // BC weight (rebrac.py:251; reproduce.py: 0.1 puzzle-3x3, 0.01 cube)
  double actor_noise = 0.2;     // σ_a (250; reproduce.py: 0 puzzle-3x3 / cube-double)
  double actor_noise_clip = 0.5;  // c (256)
  int64_t actor_freq = 2;       // target EMA period (254)
  double actor_fc_scale = 0.01; // last layer's initial scale (255)
  double actor_lr = 3e-4, critic_lr = 3e-4;
  bool fast_gradients = true;   // the critic's gradients through the fused CPU backward

  template <class V>
  void visit(V& v) {
    v("actor_hidden", actor_hidden, at_least(1));
    v("actor_layer_norm", actor_layer_norm);
    v.section("critic", critic);
    v("alpha_actor", alpha_actor, at_least(0));
    v("actor_noise", actor_noise, at_least(0));
    v("actor_noise_clip", actor_noise_clip, at_least(0));
    v("actor_freq", actor_freq, at_least(1));
    v("actor_fc_scale", actor_fc_scale, positive());
    v("actor_lr", actor_lr, positive());
    v("critic_lr", critic_lr, positive());
    v("fast_gradients", fast_gradients);
  }
};

class ReBRACModelImpl : public torch::nn::Module {
 public:
  ReBRACModelImpl(const AgentContext& ctx, const ReBRACConfig& cfg);
  torch::Tensor pi(const torch::Tensor& s);         // tanh(π(s)), s normalized
  torch::Tensor target_pi(const torch::Tensor& s);  // tanh(π̄(s)), no gradient
  ObsNormalizer normalizer{nullptr};
  MLP actor{nullptr}, target_actor{nullptr};
  CriticEnsemble critic{nullptr}, target_critic{nullptr};
  torch::Tensor updates;  // gradient steps taken (the EMA period counts them; checkpointed)
  int64_t chunk_dim = 0;
};
TORCH_MODULE(ReBRACModel);

class ReBRACAgent : public Agent {
 public:
  ReBRACAgent(const ReBRACConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  // noise [E, 1, D]: the standard normal ε of the exploration noise.
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  int64_t nfe_per_chunk() const override { return 1; }
  torch::nn::Module& model() override { return *model_; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&actor_opt_, &critic_opt_}; }
  ReBRACModel& net() { return model_; }
  // Step 2's loss on normalized states (tests).
  torch::Tensor actor_loss(const ChunkBatch& b, const torch::Tensor& s);

 private:
  torch::Tensor noisy(const torch::Tensor& a, const torch::Tensor& eps) const;
  ReBRACConfig cfg_;
  ReBRACModel model_;
  torch::optim::Adam actor_opt_, critic_opt_;
};

}  // namespace otql
