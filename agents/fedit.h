// FEdit, a BC flow with an EXPO edit policy (Dong et al. 2025, arXiv 2507.07986), as qam
// implements it (agents/fedit.py at f93efd2):
//   1. critic:  a′ = sample(s′) below, y = R + γ^h·m·(mean − ρ·std)_k Q̄_k(s′, a′) (fedit.py:23-48)
//   2. BC flow: plain CFM on the data, whole-chunk mask (fedit.py:57-66)
//   3. edit:    the edit policy's losses at a = clip(ODE_θ(s, z)), z ~ N(0, I), no gradient into
//               the flow or the critic (fedit.py:68-92; agents/edit_policy.h)
//   4. target:  Q̄ ← EMA of Q (τ; fedit.py:136); the flow has no target copy
// sample(s): N flow samples (Euler, flow.nfe steps, clipped), each edited by
// clip(a + edit.scale·e), e ~ π_e(·|s, a); the one of highest mean_k Q (fedit.py:149-180).
// Acting draws both noises: act_from_noise takes [E, N, 2·D] (the flow's, then the edit's), so
// `otql export` and `otql serve` refuse FEdit (their noise is [E, N, D]).
// Deviations (docs/agents.md): separate Adam optimizers per network (qam: one on the summed loss).
#pragma once

#include "agents/edit_policy.h"
#include "agents/flow_critic.h"

namespace otql {

struct FEditConfig : FlowCriticConfig {
  EditPolicyConfig edit;

  FEditConfig() : FlowCriticConfig(/*nfe=*/10, /*num_samples=*/1) {}  // flow_steps 10, best_of_n 1 (fedit.py:286, 288)
  template <class V>
  void visit(V& v) {
    visit_flow_critic(v);
    v.section("edit", edit);
  }
};

class FEditModelImpl : public FlowCriticModelImpl {
 public:
  FEditModelImpl(const AgentContext& ctx, const FEditConfig& cfg);
  EditPolicy edit{nullptr};
};
TORCH_MODULE(FEditModel);

class FEditAgent : public FlowCriticAgent<FEditConfig, FEditModel> {
 public:
  FEditAgent(const FEditConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  ActPath act_path() override { return {}; }  // the edit has no exported form
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&actor_opt_, &critic_opt_, &edit_opt_}; }
  // sample() for given flow noise z and edit noise eps [B·n, D] (rows b·n + j); s normalized.
  torch::Tensor sample(const torch::Tensor& s, const torch::Tensor& z, const torch::Tensor& eps, int64_t n);

 private:
  torch::optim::Adam edit_opt_;
};

}  // namespace otql
