// DSRL, diffusion steering via noise-space RL (Wagenmaker et al. 2025), the DSRL-NA form:
// the base flow v_θ̄ stays frozen and maps a noise w to an action chunk; RL acts in w-space.
//   0. base:     v_θ̄ from agent.base_checkpoint, or CFM-trained on the batches of the first
//                bc_steps updates (then frozen)
//   1. Q_A:      y = R + γ^H·m·Q̄_A(s′, a′),  a′ = flow_θ̄(s′, w′),  w′ ~ π(·|s′)
//                L_A = Σ_k mean_j (Q_A,k(s_j, a_j) − y_j)²   (real chunks a_j from the buffer)
//   2. Q_W:      L_W = Σ_k mean_j (Q_W,k(s_j, w_j) − sg(mean_k Q_A,k(s_j, flow_θ̄(s_j, w_j))))²,  w_j ~ N(0, I)
//   3. actor:    π(w|s) = b·tanh(u), u ~ N(μ_ψ(s), σ_ψ(s)) (b = noise_bound);
//                L_π = mean_j [α·log π(w_j|s_j) − mean_k Q_W,k(s_j, w_j)],  w_j ~ π (reparameterized),
//                Q_W's parameters get no gradient from it
//   4. temperature: L_α = −log α · mean_j sg(log π(w_j|s_j) + H̄),  H̄ = target_entropy_scale·dim(w)
//   5. target:   Q̄_A ← (1 − τ) Q̄_A + τ Q_A
// Inference: w ~ π(·|s) → flow_θ̄ (flow.nfe Euler steps), clipped.
#pragma once

#include "agents/flow_bc.h"
#include "otql/nn/critic.h"

namespace otql {

struct DSRLConfig {
  FlowConfig flow;                 // the base flow v_θ̄
  std::string base_checkpoint;
  int64_t bc_steps = 0;            // in-run pretraining of v_θ̄ when no checkpoint is given
  double bc_lr = 3e-4;
  CriticConfig critic;             // Q_A(s, a)
  CriticConfig noise_critic;       // Q_W(s, w)
  std::vector<int64_t> actor_hidden{256, 256, 256};
  double noise_bound = 1.5;        // b: |w| ≤ b per dimension
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;
  double alpha_lr = 3e-4;
  double init_temperature = 1.0;
  double target_entropy_scale = -0.5;

  DSRLConfig() {
    flow.nfe = 10;
    flow.clip = true;
  }
  template <class V>
  void visit(V& v) {
    v.section("flow", flow);
    v("base_checkpoint", base_checkpoint, readable_file_or_empty());
    v("bc_steps", bc_steps, at_least(0));
    v("bc_lr", bc_lr, positive());
    v.section("critic", critic);
    v.section("noise_critic", noise_critic);
    v("actor_hidden", actor_hidden, at_least(1));
    v("noise_bound", noise_bound, positive());
    v("actor_lr", actor_lr, positive());
    v("critic_lr", critic_lr, positive());
    v("alpha_lr", alpha_lr, positive());
    v("init_temperature", init_temperature, positive());
    v("target_entropy_scale", target_entropy_scale);
  }
};

class DSRLModelImpl : public torch::nn::Module {
 public:
  DSRLModelImpl(const AgentContext& ctx, const DSRLConfig& cfg);
  // w = b·tanh(u), u ~ N(μ(s), σ(s)) reparameterized, and log π(w|s). s normalized.
  std::pair<torch::Tensor, torch::Tensor> sample_noise(const torch::Tensor& s);
  // log π(w|s) for given pre-tanh u (tests check it against the change of variables).
  torch::Tensor log_prob(const torch::Tensor& s, const torch::Tensor& u);
  torch::Tensor decode(const torch::Tensor& s, const torch::Tensor& w);  // flow_θ̄(s, w), no gradient
  FlowPolicy base{nullptr};
  MLP actor{nullptr};  // s → [μ, log σ]
  CriticEnsemble q_a{nullptr}, target_q_a{nullptr}, q_w{nullptr};
  torch::Tensor log_alpha, updates;
  double bound;
  int64_t nfe;
};
TORCH_MODULE(DSRLModel);

class DSRLAgent : public Agent {
 public:
  DSRLAgent(const DSRLConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  int64_t nfe_per_chunk() const override { return cfg_.flow.nfe; }
  torch::nn::Module& model() override { return *model_; }
  std::vector<torch::optim::Optimizer*> optimizers() override {
    return {&bc_opt_, &actor_opt_, &qa_opt_, &qw_opt_, &alpha_opt_};
  }
  DSRLModel& net() { return model_; }

 private:
  DSRLConfig cfg_;
  DSRLModel model_;
  torch::optim::Adam bc_opt_, actor_opt_, qa_opt_, qw_opt_, alpha_opt_;
};

}  // namespace otql
