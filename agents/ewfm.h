// EWFM, energy-weighted flow matching (adapted as in the OTQL paper): the same critic and
// advantage as OTQL, but the tilt enters as per-sample weights of an independent-coupling
// CFM loss instead of through the coupling:
//   1. critic:     as OTQL (a′ best of N flow samples, pessimistic target)
//   2. advantage:  A_j = Q(s_j, a_j) − V̂(s_j), V̂ over K_v samples of π_θ
//   3. weights:    w_j = min(e^{λ A_j}, w_max) / mean_b(w_b)
//   4. actor:      L = mean_j w_j ‖v_θ(t, x_t | s_j) − (a_j − z_j)‖²,  (z_j, a_j) independent
//   5. target:     Q̄ ← (1 − τ) Q̄ + τ Q
// Inference: NFE 10 Euler steps (N = 1: no best-of-N unless num_samples > 1).
#pragma once

#include "agents/flow_critic.h"

namespace otql {

struct EWFMConfig : FlowCriticConfig {
  double lambda = 3.0;
  double w_max = 100.0;
  int64_t num_value_samples = 4;  // K_v
  std::string base_checkpoint;    // optional flow_bc checkpoint to start v_θ from

  EWFMConfig() : FlowCriticConfig(/*nfe=*/10, /*num_samples=*/1) {}
  template <class V>
  void visit(V& v) {
    visit_flow_critic(v);
    v("lambda", lambda, at_least(0));
    v("w_max", w_max, positive());
    v("num_value_samples", num_value_samples, at_least(1));
    v("base_checkpoint", base_checkpoint, readable_file_or_empty());
  }
};

class EWFMAgent : public FlowCriticAgent<EWFMConfig, FlowCriticModel> {
 public:
  EWFMAgent(const EWFMConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
};

}  // namespace otql
