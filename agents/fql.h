// FQL, flow Q-learning (Park, Li & Levine 2025; reference seohongpark/fql agents/fql.py). A BC
// flow v_θ trained by CFM and a one-step policy μ_ω(s, z) that distills it while maximizing Q.
// With runner.horizon = 1 this is FQL; with chunks (H > 1) it is QC-FQL (ColinQiyangLi/qc
// agents/acfql.py, "distill-ddpg"), and results are labelled so. Each update (one joint step
// in the reference: every term uses the networks from before the update):
//   1. target:  y = R + γ^H·m·Q̄(s′, a′),  a′ = clip(μ_ω(s′, z′)),  z′ ~ N(0, I)
//   2. EMA:     Q̄ ← (1 − τ) Q̄ + τ Q   (Q before this update)
//   3. actor:   L(θ, ω) = L_CFM(θ) + α·‖μ_ω(s, z) − sg(clip(ODE_θ(s, z)))‖² − λ_Q·mean_k Q_k(s, clip(μ_ω(s, z)))
//               the distillation on the UNclipped μ_ω, the Q term on the clipped one; ODE_θ:
//               Euler with flow.nfe steps from the same z, detached; the critic's parameters get
//               no gradient (only the action does); λ_Q = sg(1/mean|Q|) with normalize_q_loss,
//               else 1. L_CFM and the distillation term are per-dimension means, as the reference.
//   4. critic:  L_Q = Σ_k mean_j (Q_k(s_j, a_j) − y_j)²
// The reference's q_agg = min (antmaze) is critic.rho = 1 with K = 2 (mean − std = min of two).
// Inference: clip(μ_ω(s, z)), one network evaluation per chunk (NFE 1), no best-of-N.
#pragma once

#include "agents/flow_critic.h"

namespace otql {

struct FQLConfig {
  FlowConfig flow;                 // the BC flow; flow.nfe: Euler steps of the distillation target
  std::vector<int64_t> actor_hidden{256, 256, 256};
  bool actor_layer_norm = false;
  CriticConfig critic;
  double alpha = 10.0;             // distillation weight (the paper used 300 on manipulation)
  bool normalize_q_loss = false;
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;
  bool fast_sampling = true;       // the distillation target through the fused CPU forward
  bool fast_gradients = true;      // the critic's gradients through the fused CPU backward
  std::string base_checkpoint;     // optional flow_bc checkpoint to start the BC flow from (online
                                   // post-training); the one-step actor starts fresh

  FQLConfig() {
    flow.nfe = 10;
    flow.clip = true;
  }
  template <class V>
  void visit(V& v) {
    v.section("flow", flow);
    v("actor_hidden", actor_hidden, at_least(1));
    v("actor_layer_norm", actor_layer_norm);
    v.section("critic", critic);
    v("alpha", alpha, at_least(0));
    v("normalize_q_loss", normalize_q_loss);
    v("actor_lr", actor_lr, positive());
    v("critic_lr", critic_lr, positive());
    v("fast_sampling", fast_sampling);
    v("fast_gradients", fast_gradients);
    v("base_checkpoint", base_checkpoint, readable_file_or_empty());
  }
};

// The BC flow, the critic and its target (FlowCriticModel), plus the one-step policy μ_ω.
class FQLModelImpl : public FlowCriticModelImpl {
 public:
  FQLModelImpl(const AgentContext& ctx, const FQLConfig& cfg);
  // μ_ω(s, z) as the network gives it, and clipped to [−1, 1]; s normalized.
  torch::Tensor one_step_raw(const torch::Tensor& s, const torch::Tensor& z);
  torch::Tensor one_step(const torch::Tensor& s, const torch::Tensor& z);
  MLP actor{nullptr};
};
TORCH_MODULE(FQLModel);

class FQLAgent : public Agent {
 public:
  FQLAgent(const FQLConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  ActPath act_path() override;
  int64_t nfe_per_chunk() const override { return 1; }
  torch::nn::Module& model() override { return *model_; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&actor_opt_, &critic_opt_}; }

  // The actor loss's terms for given noise z (tests check each against its formula).
  struct ActorTerms {
    torch::Tensor cfm, distill, q, total;
  };
  ActorTerms actor_terms(const ChunkBatch& b, const torch::Tensor& z);
  FQLModel& net() { return model_; }

 private:
  // What the actor loss needs, drawn for the whole batch before the rows are split.
  struct ActorInputs {
    torch::Tensor s, z;  // normalized states, noise of μ_ω and of the distillation target
    torch::Tensor target;  // sg(clip(ODE_θ(s, z))), the distillation target
    CFMPairs pairs;      // the BC flow's CFM pairs
    double lam = 1.0;    // Q-loss scale
  };
  ActorInputs actor_inputs(const ChunkBatch& b, const torch::Tensor& z);
  ActorTerms block_terms(const ActorInputs& in, int64_t lo, int64_t hi);
  FQLConfig cfg_;
  FQLModel model_;
  torch::optim::Adam actor_opt_, critic_opt_;
};

}  // namespace otql
