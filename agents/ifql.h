// IFQL, the flow version of IDQL (qam agents/ifql.py at f93efd2):
//   1. value:   L_V = mean_b L_κ(q − V(s)), q = (mean − ρ·std)_k Q̄_k(s, a) on the dataset chunk,
//               L_κ(u) = |κ − 1(u < 0)|·u² (expectile κ; ifql.py:24-45)
//   2. critic:  y = R + γ^h·m·V(s′) (the value net, no target copy; ifql.py:47-64)
//   3. actor:   plain CFM of the flow on the data (BC; ifql.py:66-85)
//   4. target:  Q̄ ← EMA of Q (ifql.py:124)
// Inference: N = 32 flow samples (Euler, flow.nfe = 10, clipped), the one with the highest
// min_k Q_k (the online critic's minimum, not its mean; ifql.py:138-164).
// Losses 1-3 come from the networks before the update (one joint step in qam): y uses V from
// before the value step.
#pragma once

#include "agents/flow_critic.h"

namespace otql {

struct IFQLConfig : FlowCriticConfig {
  double kappa = 0.9;  // ifql.py:259 (reproduce.py: 0.95 puzzle-3x3 / cube-triple, 0.9 cube-double / scene)
  std::vector<int64_t> value_hidden{256, 256, 256, 256};  // qam: value_hidden_dims 4×512, LayerNorm
  double value_lr = 3e-4;

  IFQLConfig() : FlowCriticConfig(/*nfe=*/10, /*num_samples=*/32) {}  // flow_steps 10, num_samples 32 (ifql.py:256-262)
  template <class V>
  void visit(V& v) {
    visit_flow_critic(v);
    v("kappa", kappa, in_range(0, 1));
    v("value_hidden", value_hidden, at_least(1));
    v("value_lr", value_lr, positive());
  }
};

class IFQLAgent : public FlowCriticAgent<IFQLConfig, FlowValueModel> {
 public:
  IFQLAgent(const IFQLConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  // Ranking by the heads' minimum has no exported form yet: `otql export` refuses IFQL.
  ActPath act_path() override { return {}; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&actor_opt_, &critic_opt_, &value_opt_}; }
  // The expectile loss of V toward q (tests check it against its formula).
  static torch::Tensor expectile_loss(const torch::Tensor& q, const torch::Tensor& v, double kappa);

 private:
  torch::optim::Adam value_opt_;
};

}  // namespace otql
