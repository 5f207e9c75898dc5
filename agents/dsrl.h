// DSRL, diffusion steering via noise-space RL (Wagenmaker et al. 2025), in the form the OTQL
// paper's offline table uses: ColinQiyangLi/qam agents/dsrl.py (its released results equal the
// paper's DSRL column). A BC flow v_θ maps a noise w to an action chunk; RL acts in w-space.
// One joint step in the reference, so every term below uses the networks from before the update:
//   1. Q_A target: y = R + γ^H·m·(mean − ρ std)_k Q̄_A,k(s′, a′),  a′ = flow_θ̄(s′, w′), w′ ~ π(·|s′)
//   2. Q_W target: Q_A,k(s_j, flow_θ̄(s_j, w_j)) per head k,  w_j ~ N(0, I) (unclipped)
//   3. EMAs:       Q̄_A ← (1 − τ) Q̄_A + τ Q_A,  θ̄ ← (1 − τ) θ̄ + τ θ   (flow_θ̄ decodes everything)
//   4. actor:      π(w|s) = b·tanh(u), u ~ N(μ_ψ(s), σ_ψ(s)) (b = noise_bound);
//                  L_π = mean_j [α·log π̃(w̃_j|s_j) − mean_k Q_W,k(s_j, w_j)], w̃ = tanh u, reparameterized;
//                  log π̃ is the density of w̃ (no log b term, as the reference); Q_W frozen
//   5. temperature: L_α = α · mean_j (−sg(log π̃) − H̄),  H̄ = target_entropy_scale·dim(w)
//   6. Q_W:        L_W = Σ_k mean_j (Q_W,k(s_j, w_j) − target_k)²
//   7. Q_A:        L_A = Σ_k mean_j (Q_A,k(s_j, a_j) − y_j)²   (real chunks a_j from the buffer)
//   8. BC flow:    the CFM loss (eq. 1) on the batch, every step
// base_mode: frozen is DSRL-NA instead: v_θ̄ from agent.base_checkpoint or bc_steps of CFM
// in the run, then frozen, and it decodes directly (no EMA, no step 8).
// Inference: w ~ π(·|s) → flow_θ̄ (flow.nfe Euler steps), clipped.
#pragma once

#include "agents/flow_bc.h"
#include "otql/nn/critic.h"

namespace otql {

struct DSRLConfig {
  FlowConfig flow;                 // the BC flow v_θ (decoded through its EMA v_θ̄)
  std::string base_mode = "joint";  // joint (qam, the paper's baseline) | frozen (DSRL-NA)
  std::string base_checkpoint;     // a flow_bc checkpoint to start v_θ from
  int64_t bc_steps = 0;            // frozen mode: in-run pretraining of v_θ̄ when no checkpoint is given
  double bc_lr = 3e-4;
  CriticConfig critic;             // Q_A(s, a)
  CriticConfig noise_critic;       // Q_W(s, w): as many heads as Q_A (each distills its own)
  std::vector<int64_t> actor_hidden{256, 256, 256};
  double noise_bound = 1.5;        // b: |w| ≤ b per dimension
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;
  double alpha_lr = 3e-4;
  double init_temperature = 1.0;
  double target_entropy_scale = -0.5;
  bool fast_sampling = true;       // decoding (no grad) through the fused CPU forward
  bool fast_gradients = true;      // Q_A's and the BC flow's gradients through the fused CPU backward

  DSRLConfig() {
    flow.nfe = 10;
    flow.clip = true;
  }
  template <class V>
  void visit(V& v) {
    v.section("flow", flow);
    v("base_mode", base_mode, one_of({"joint", "frozen"}));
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
    v("fast_sampling", fast_sampling);
    v("fast_gradients", fast_gradients);
  }
};

class DSRLModelImpl : public torch::nn::Module {
 public:
  DSRLModelImpl(const AgentContext& ctx, const DSRLConfig& cfg);
  // w = b·tanh(u), u ~ N(μ(s), σ(s)) reparameterized, and log π(w|s). s normalized.
  std::pair<torch::Tensor, torch::Tensor> sample_noise(const torch::Tensor& s);
  // The same w for a given standard normal ε (u = μ + σ·ε), without log π: what act() decodes.
  torch::Tensor noise_from(const torch::Tensor& s, const torch::Tensor& eps);
  // log π̃(w̃|s) of w̃ = tanh u for given pre-tanh u (tests check it against the change of variables).
  torch::Tensor log_prob(const torch::Tensor& s, const torch::Tensor& u);
  torch::Tensor decode(const torch::Tensor& s, const torch::Tensor& w);  // flow_θ̄(s, w), no gradient
  FlowPolicy base{nullptr}, target_base{nullptr};  // v_θ and its EMA v_θ̄ (joint mode)
  MLP actor{nullptr};  // s → [μ, log σ]
  CriticEnsemble q_a{nullptr}, target_q_a{nullptr}, q_w{nullptr};
  torch::Tensor log_alpha, updates;
  double bound;
  int64_t nfe;
  bool joint, fused;
};
TORCH_MODULE(DSRLModel);

class DSRLAgent : public Agent {
 public:
  DSRLAgent(const DSRLConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  ActPath act_path() override;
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
