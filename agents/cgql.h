// CGQL, classifier-guidance Q-learning (qam agents/cgql.py at f93efd2), its "simple" mode, the
// one reproduce.py lists as CGQL (CGQL_MSE / CGQL_LINEX need a time-conditioned critic and are
// not built). A BC flow, a critic, and sampling guided by the critic's action gradient:
//   sample:  x_0 ~ N(0, I); for i = 0 … T−1, t = i/T: v = v_θ̄(s, x, t) (the flow's EMA with
//            target_guidance, else v_θ); for i > 0, v += (inv_temp·(1 − t)·∇_x mean_k Q_k(s, x) + x)
//            ·guidance_coef / t (the online critic at the unclipped x); x ← x + v/T; then
//            clip, and the best of N by mean_k Q (cgql.py:157-214)
//   1. critic:  a′ = sample(s′), y = R + γ^h·m·(mean − ρ·std)_k Q̄_k(s′, a′) (cgql.py:28-83)
//   2. actor:   plain CFM of v_θ on the data, whole-chunk mask (cgql.py:85-104)
//   3. targets: Q̄ ← EMA of Q, v_θ̄ ← EMA of v_θ (τ; cgql.py:141-142)
// Every loss reads the networks from before the update. The gradient guidance has no exported
// form: `otql export` and `otql serve` refuse CGQL.
// Deviations (docs/agents.md): separate Adam optimizers (qam: one on the summed loss); qam's
// critic takes t = 1 as an extra input in simple mode (a constant: the same function class).
#pragma once

#include "agents/flow_critic.h"

namespace otql {

struct CGQLConfig : FlowCriticConfig {
  double inv_temp = 1.0;         // cgql.py:319 (reproduce.py:37-49: 10 on every domain)
  double guidance_coef = 0.1;    // cgql.py:320 (reproduce.py:37-49: 0.01 on cube-double and humanoidmaze)
  bool target_guidance = true;   // the EMA flow samples (cgql.py:325)

  CGQLConfig() : FlowCriticConfig(/*nfe=*/10, /*num_samples=*/1) {}  // flow_steps 10, best_of_n 1 (cgql.py:310, 312)
  template <class V>
  void visit(V& v) {
    visit_flow_critic(v);
    v("inv_temp", inv_temp, at_least(0));
    v("guidance_coef", guidance_coef, at_least(0));
    v("target_guidance", target_guidance);
  }
};

class CGQLModelImpl : public FlowCriticModelImpl {
 public:
  CGQLModelImpl(const AgentContext& ctx, const CGQLConfig& cfg);
  FlowPolicy target_flow{nullptr};  // v_θ̄
};
TORCH_MODULE(CGQLModel);

class CGQLAgent : public FlowCriticAgent<CGQLConfig, CGQLModel> {
 public:
  CGQLAgent(const CGQLConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  ActPath act_path() override { return {}; }
  // The guided sample for given noise z [B·n, D] (rows b·n + j), s normalized, before the clip
  // and the ranking when `raw` (tests check one step against the formula).
  torch::Tensor sample(const torch::Tensor& s, const torch::Tensor& z, int64_t n, bool raw = false);
};

}  // namespace otql
