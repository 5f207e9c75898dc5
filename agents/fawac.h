// FAWAC, advantage-weighted flow matching (qam agents/fawac.py at f93efd2):
//   1. critic:  a′ = one flow sample (Euler, flow.nfe, clipped), the chunked pessimistic target
//               (fawac.py:20-35)
//   2. value:   L_V = mean_{k,b} (Q̄_k(s, a) − V(s))² on the dataset chunks, the target heads
//               (fawac.py:37-39; qam adds it to the critic loss)
//   3. actor:   CFM on the data weighted by w = min(exp(inv_temp·(mean_k Q_k(s, a) − V(s))), 100),
//               not normalized (fawac.py:49-75)
//   4. target:  Q̄ ← EMA of Q (fawac.py:111)
// Inference: one flow sample (no best-of-N; fawac.py:124-150). Losses from the networks before
// the update (qam: one joint step); qam's whole-chunk mask on 2 and 3.
#pragma once

#include "agents/flow_critic.h"

namespace otql {

struct FAWACConfig : FlowCriticConfig {
  double inv_temp = 10.0;  // fawac.py:243 (reproduce.py: 0.8 puzzle-3x3 / cube, 6.4 scene)
  double w_max = 100.0;    // the weights' clip (fawac.py:65)
  std::vector<int64_t> value_hidden{256, 256, 256, 256};  // qam: 4×512, LayerNorm
  double value_lr = 3e-4;

  FAWACConfig() : FlowCriticConfig(/*nfe=*/10, /*num_samples=*/1) {}
  template <class V>
  void visit(V& v) {
    visit_flow_critic(v);
    v("inv_temp", inv_temp, at_least(0));
    v("w_max", w_max, positive());
    v("value_hidden", value_hidden, at_least(1));
    v("value_lr", value_lr, positive());
  }
};

class FAWACAgent : public FlowCriticAgent<FAWACConfig, FlowValueModel> {
 public:
  FAWACAgent(const FAWACConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&actor_opt_, &critic_opt_, &value_opt_}; }
  // w = min(exp(inv_temp·(mean_k Q_k(s, a) − V(s))), w_max), no gradient (tests).
  torch::Tensor weights(const torch::Tensor& s, const torch::Tensor& actions);

 private:
  torch::optim::Adam value_opt_;
};

}  // namespace otql
