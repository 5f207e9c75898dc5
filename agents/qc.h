// QC, Q-chunking with best-of-N sampling (Li, Zhou & Levine 2025). The actor is only the BC
// flow over action chunks; the critic does the steering through best-of-N:
//   1. critic:  a′ = argmax over N candidates of mean_k Q_k(s′, ·) under the ONLINE critic,
//               candidates = clip(Euler_θ(s′, z_n), NFE steps), z_n ~ N(0, I), n = 1..N;
//               y = R + γ^H·m·Q̄(s′, a′) with the TARGET critic;  L_Q = Σ_k mean_j (Q_k − y)²
//   2. actor:   the valid-masked CFM loss of the BC flow (no Q term)
//   3. target:  Q̄ ← (1 − τ) Q̄ + τ Q
// Inference: the same best-of-N (N = 32, NFE 10 by default), the chunk run open loop.
#pragma once

#include "agents/flow_bc.h"
#include "otql/nn/critic.h"

namespace otql {

struct QCConfig {
  FlowConfig flow;
  CriticConfig critic;
  int64_t num_samples = 32;  // N
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;

  QCConfig() {
    flow.nfe = 10;
    flow.clip = true;
  }
  template <class V>
  void visit(V& v) {
    v.section("flow", flow);
    v.section("critic", critic);
    v("num_samples", num_samples, at_least(1));
    v("actor_lr", actor_lr, positive());
    v("critic_lr", critic_lr, positive());
  }
};

class QCModelImpl : public torch::nn::Module {
 public:
  QCModelImpl(const AgentContext& ctx, const QCConfig& cfg);
  FlowPolicy flow{nullptr};
  CriticEnsemble critic{nullptr}, target_critic{nullptr};
};
TORCH_MODULE(QCModel);

class QCAgent : public Agent {
 public:
  QCAgent(const QCConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  int64_t nfe_per_chunk() const override { return cfg_.flow.nfe * cfg_.num_samples; }
  torch::nn::Module& model() override { return *model_; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&actor_opt_, &critic_opt_}; }
  QCModel& net() { return model_; }

 private:
  QCConfig cfg_;
  QCModel model_;
  torch::optim::Adam actor_opt_, critic_opt_;
};

}  // namespace otql
