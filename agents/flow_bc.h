// flow_bc: conditional flow matching on action chunks (the base flow v_θ̄ of OTQL).
//   L(θ) = E ‖v_θ(t, x_t | s) − (a − z)‖²,  x_t = t a + (1 − t) z   (OTQL paper eq. 1)
// with any coupling of otql/coupling.h between noise z and dataset chunks a, conditioned on
// the normalized state. Inference: Euler with `flow.nfe` steps, clipped to [−1, 1].
#pragma once

#include "agents/agent.h"
#include "otql/ot/coupling.h"
#include "otql/nn/flow.h"

namespace otql {

struct FlowBCConfig {
  FlowConfig flow;
  CouplingConfig coupling;
  double lr = 3e-4;
  bool fast_gradients = true;  // the CFM gradients through the fused CPU backward (otql/nn/fast_backward.h)

  FlowBCConfig() {
    coupling.kind = "independent";
    flow.clip = true;
  }
  template <class V>
  void visit(V& v) {
    v.section("flow", flow);
    v.section("coupling", coupling);
    v("lr", lr, positive());
    v("fast_gradients", fast_gradients);
  }
};

// The networks of a flow policy: normalizer + vector field (shared by flow_bc and otql).
class FlowPolicyImpl : public torch::nn::Module {
 public:
  FlowPolicyImpl(const AgentContext& ctx, const FlowConfig& cfg);
  // Euler samples for normalized conditions c [B, do] from fresh noise: [B, H·da].
  torch::Tensor sample(const torch::Tensor& c, int64_t nfe);
  // The two halves of sample(): noise z ~ N(0, I) [rows, H·da] on c's device, and Euler from z.
  torch::Tensor noise(int64_t rows, const torch::Tensor& c) const;
  torch::Tensor integrate(const torch::Tensor& z, const torch::Tensor& c, int64_t nfe);
  ObsNormalizer normalizer{nullptr};
  VectorField field{nullptr};
  FlowConfig cfg;
  int64_t chunk_dim;
};
TORCH_MODULE(FlowPolicy);

// The CFM loss (eq. 1) on a batch through `coupling` (advantage only for wcot), with
// optional per-sample weights (EWFM) and the chunk-tail mask, plus coupling diagnostics.
// Shared by every agent that trains a flow; they differ in the coupling and the weights.
struct CFMTerm {
  torch::Tensor loss;
  Metrics diagnostics;
};
// The inputs of that loss for one batch: noise and chunks paired by the coupling, the pairs'
// conditions, times, optional weights and chunk-tail masks, gathered by row; and the CFM
// loss (a mean) of pairs [lo, hi), so that a caller can split the rows into blocks.
struct CFMPairs {
  torch::Tensor z, a, c, t, w, mask;
  Metrics diagnostics;
};
CFMPairs cfm_pairs(FlowPolicy& policy, const CouplingConfig& coupling, const ChunkBatch& batch,
                   const torch::Tensor& advantage = {}, const torch::Tensor& weights = {});
torch::Tensor pairs_loss(FlowPolicy& policy, const CFMPairs& pairs, int64_t lo, int64_t hi);
CFMTerm cfm_term(FlowPolicy& policy, const CouplingConfig& coupling, const ChunkBatch& batch,
                 const torch::Tensor& advantage = {}, const torch::Tensor& weights = {});
// cfm_term, then one optimizer step on it; metrics: actor_loss and the diagnostics. `fused`:
// the gradients through the fused CPU backward (otql/nn/fast_backward.h) where it can run.
// `beside_coupling`: work that shares nothing with this step, run on a second thread while the
// (serial) coupling runs (run_alongside, otql/nn/row_blocks.h).
Metrics cfm_step(FlowPolicy& policy, torch::optim::Optimizer& opt, const CouplingConfig& coupling,
                 const ChunkBatch& batch, const torch::Tensor& advantage = {}, const torch::Tensor& weights = {},
                 bool fused = false, const std::function<void()>& beside_coupling = {});

// The batch with qam's chunk mask: a chunk's every step counts iff its last step is valid
// (qam agents/*.py: `valid[..., -1]` on every loss), instead of the per-step tail mask.
ChunkBatch whole_chunk_mask(const ChunkBatch& batch);

// Loads a flow_bc checkpoint into `policy` (the base flow v_θ̄ of otql, ewfm and dsrl);
// throws std::invalid_argument naming agent.base_checkpoint and the file.
void load_base_flow(FlowPolicy& policy, const std::string& path);

class FlowBCAgent : public Agent {
 public:
  FlowBCAgent(const FlowBCConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  ActPath act_path() override;
  int64_t nfe_per_chunk() const override { return cfg_.flow.nfe; }
  torch::nn::Module& model() override { return *policy_; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&opt_}; }

 private:
  FlowBCConfig cfg_;
  FlowPolicy policy_;
  torch::optim::Adam opt_;
};

}  // namespace otql
