// SAC, soft actor-critic, as OGBench trains its walking experts (impls/agents/sac.py at 1d41409,
// networks impls/utils/networks.py; settings data_gen_scripts/commands.sh:4, 8), one update:
//   1. critic:  a′ ~ π(·|s′), y = R + γ^k·m·(agg_k Q̄_k(s′, a′) − α·log π(a′|s′)), agg = min
//               (min_q) or mean (sac.py:20-42); L_Q = Σ_k mean_b (Q_k(s, a) − y)²
//   2. actor:   a ~ π(·|s) reparameterized, L_π = mean_b (sg(α)·log π(a|s) − agg_k Q_k(s, a)), the
//               online critic frozen (sac.py:44-57)
//   3. alpha:   L_α = α·(H − H̄), H = −mean sg(log π), H̄ = −target_entropy_multiplier·|A| (sac.py:59-62)
//   4. target:  Q̄ ← EMA of Q (τ; sac.py:115)
// π: an MLP (GELU, activate_final) → mean and log σ heads (variance-scaling init 0.01, fan_avg,
// uniform; log σ clipped to [−5, 2]) → tanh-squashed Gaussian (networks.py:143-216). Acting
// samples π (exploration, temperature 1); evaluations take tanh(μ) (temperature 0,
// main_sac.py:40). Every term reads the networks from before the update (one joint step there).
// With chunks (runner.horizon > 1) the actions are whole chunks and k the chunk's valid length.
// Deviations (docs/agents.md): separate Adam optimizers (OGBench: one on the summed loss, the same
// learning rate); the critic loss a sum over heads (OGBench: a mean; a constant factor).
#pragma once

#include "agents/actor_critic.h"
#include "otql/nn/mlp.h"

namespace otql {

struct SACConfig {
  std::vector<int64_t> actor_hidden{256, 256};  // sac.py:204 actor_hidden_dims
  CriticConfig critic;                          // 2 critics of 256-256, no LayerNorm (sac.py:205-206; networks.py:289)
  bool min_q = true;                            // agg over the two heads (sac.py:213; humanoid: false)
  double target_entropy_multiplier = 0.5;       // H̄ = −0.5·|A| (sac.py:209)
  double actor_fc_scale = 0.01;                 // the heads' init scale (sac.py:212)
  double log_std_min = -5;                      // (sac.py:166)
  double lr = 1e-4;                             // (sac.py:202; actor, critic and α alike)
  SACConfig() {
    critic.num_critics = 2, critic.hidden = {256, 256}, critic.layer_norm = false, critic.tau = 0.005;
  }
  template <class V>
  void visit(V& v) {
    v("actor_hidden", actor_hidden, at_least(1));
    v.section("critic", critic);
    v("min_q", min_q);
    v("target_entropy_multiplier", target_entropy_multiplier);
    v("actor_fc_scale", actor_fc_scale, positive());
    v("log_std_min", log_std_min);
    v("lr", lr, positive());
  }
};

class SACModelImpl : public torch::nn::Module {
 public:
  SACModelImpl(const AgentContext& ctx, const SACConfig& cfg);
  ObsNormalizer normalizer{nullptr};
  MLP actor{nullptr};  // s → [μ, log σ]
  CriticEnsemble critic{nullptr}, target_critic{nullptr};
  torch::Tensor log_alpha;
  int64_t chunk_dim = 0;
};
TORCH_MODULE(SACModel);

class SACAgent : public Agent {
 public:
  SACAgent(const SACConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  // noise [E, 1, D]: the standard normal ε of u = μ + σ·ε (ignored while evaluating: tanh(μ)).
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  void set_evaluating(bool on) override { evaluating_ = on; }
  int64_t nfe_per_chunk() const override { return 1; }
  torch::nn::Module& model() override { return *model_; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&actor_opt_, &critic_opt_, &alpha_opt_}; }
  SACModel& net() { return model_; }
  double target_entropy() const { return target_entropy_; }
  // agg_k of Q [K, B] (min or mean).
  torch::Tensor aggregate(const torch::Tensor& q) const;

 private:
  SACConfig cfg_;
  SACModel model_;
  double target_entropy_;
  bool evaluating_ = false;
  torch::optim::Adam actor_opt_, critic_opt_, alpha_opt_;
};

}  // namespace otql
