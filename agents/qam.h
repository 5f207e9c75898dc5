// QAM, Q-learning with adjoint matching (Li et al., arXiv 2601.14234; qam agents/qam.py at
// f93efd2), and its two variants, as qam's one agent with two switches (qam.py:365: at most one):
//   QAM-F (qam_fql, fql_alpha > 0): a one-step policy μ_ω(s, z) distilled from the fine flow
//     while maximizing Q, L = fql_alpha·mean (μ_ω(s, z) − sg ODE_f(s, z))² − mean_k Q_k(s, clip μ_ω)
//     (qam.py:151-172); it acts, and gives a′ (qam.py:277-280);
//   QAM-E (qam_edit, edit.scale > 0): an EXPO edit policy on the fine flow's samples
//     (agents/edit_policy.h; qam.py:174-210), applied at acting and for a′ (qam.py:286-289).
// Both read the critic and the fine flow from before the update. QAM itself:
//   1. critic:  a′ = the fine flow's ODE sample (clipped), y = R + γ^h·m·(mean − ρ·std)Q̄(s′, a′)
//               (qam.py:24-47; the shared chunked target)
//   2. BC flow: CFM on v_β's online copy, per-dimension mean (qam.py:113-122)
//   3. forward: the memoryless SDE of the fine flow, x_{i+1} = x_i + h(2v_f − x_i/(t_i + h)) +
//               √h·σ(t_i)·ε, σ(t) = √(2(1 − t + h)/(t + h)), h = 1/T; the last step plain Euler
//               with the base flow v_β (the EMA of the BC flow) (qam.py:49-77, 132)
//   4. adjoint: ã_T = −inv_temp·∇_a mean_k Q̄_k(s, clip(a)) at x_T (qam.py:78-85); backward
//               ã ← ã + h·ãᵀ∂b/∂x at x_i, b(x) = 2v_β(s, x, t_i + h) − x/(t_i + h) (qam.py:91-102)
//   5. actor:   L = mean_b Σ_i Σ_d ((v_f − v_β)(s, x_i, t_i)·2/σ_i + σ_i·ã_i)² on the fine flow
//               (qam.py:131-145)
//   6. targets: Q̄ ← EMA of Q, v_β ← EMA of the BC flow (τ; qam.py:244-245)
// Inference: the fine flow's deterministic Euler ODE (flow.nfe steps, clipped; the BC flow's
// when inv_temp = 0, qam.py:282-283), edited (QAM-E) or the one-step policy's clip(μ_ω) (QAM-F),
// best of N by mean_k Q when num_samples > 1 (qam.py:258-320). QAM-E draws two noises: its
// act_from_noise takes [E, N, 2·D] (flow, then edit), so export and serve refuse it.
// Deviations (docs/agents.md): separate Adam optimizers for critic, BC flow and fine flow, each
// with its own global-norm clip (qam: one optimizer on the summed loss, one clip over all of
// them); the chunk mask is the buffer's per-step one in the critic (as every agent here) and
// qam's whole-chunk one in the BC flow; time enters the flow as the configured features.
#pragma once

#include "agents/edit_policy.h"
#include "agents/flow_critic.h"

namespace otql {

struct QAMConfig : FlowCriticConfig {
  double inv_temp = 0.3;          // qam.py:434
  bool target_base = true;        // v_β = EMA of the BC flow (qam.py:439 target_actor)
  bool clip_adjoint = true;       // ∇Q at clip(x_T) (qam.py:441 clip_adj)
  bool target_critic_grad = true; // ∇Q of the target critic (qam.py:443 use_target_grad)
  double grad_clip = 1.0;         // global gradient-norm clip per optimizer, 0: none (qam.py:442, 387-391)
  double bc_lr = 3e-4;            // the BC flow's Adam (qam.py:412 lr)
  double fql_alpha = 0;           // QAM-F's distillation weight (qam.py:435; 0: no one-step policy)
  EditPolicyConfig edit;          // QAM-E: edit.scale > 0 (qam.py:436 edit_scale; 0: no edit policy)

  QAMConfig() : FlowCriticConfig(/*nfe=*/10, /*num_samples=*/1) { edit.scale = 0; }  // flow_steps 10, best_of_n 1 (qam.py:429-431)
  template <class V>
  void visit(V& v) {
    visit_flow_critic(v);
    v("inv_temp", inv_temp, at_least(0));
    v("target_base", target_base);
    v("clip_adjoint", clip_adjoint);
    v("target_critic_grad", target_critic_grad);
    v("grad_clip", grad_clip, at_least(0));
    v("bc_lr", bc_lr, positive());
    v("fql_alpha", fql_alpha, at_least(0));
    v.section("edit", edit);
  }
};
// The presets `qam_fql` and `qam_edit` (reproduce.py's QAM_FQL, QAM_EDIT): fql_alpha 30 and
// edit.scale 0.1, the values reproduce.py uses on most domains (the task configs set theirs).
struct QAMFQLConfig : QAMConfig {
  QAMFQLConfig() { fql_alpha = 30; }
};
struct QAMEditConfig : QAMConfig {
  QAMEditConfig() { edit.scale = 0.1; }
};

// flow: the fine flow (acts); bc_flow: the BC flow; target_bc_flow: its EMA (v_β).
class QAMModelImpl : public FlowCriticModelImpl {
 public:
  QAMModelImpl(const AgentContext& ctx, const QAMConfig& cfg);
  FlowPolicy bc_flow{nullptr}, target_bc_flow{nullptr};
  MLP one_step{nullptr};     // QAM-F: [s, z] → μ_ω (the flow's hidden sizes, as qam's actor def)
  EditPolicy edit{nullptr};  // QAM-E
};
TORCH_MODULE(QAMModel);

class QAMAgent : public FlowCriticAgent<QAMConfig, QAMModel> {
 public:
  QAMAgent(const QAMConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  ActPath act_path() override;
  std::vector<torch::optim::Optimizer*> optimizers() override;

  // What acts and gives a′, for given noise z (and the edit's eps, QAM-E) [B·n, D], rows b·n + j,
  // s normalized: the best of n by mean_k Q. No gradient.
  torch::Tensor sample(const torch::Tensor& s, const torch::Tensor& z, const torch::Tensor& eps, int64_t n);
  // QAM-F's loss terms at noise z (tests check them against the formula).
  struct OneStepTerms {
    torch::Tensor distill, q, total;
  };
  OneStepTerms one_step_terms(const torch::Tensor& s, const torch::Tensor& z);

  // Steps 3-4 for given noises (x_0 [B, D] and the SDE's ε [T−1, B, D]): the states x_i and
  // times t_i of every step (rows i·B + b), and the lean adjoints ã_i there. Tests check them.
  struct Adjoint {
    torch::Tensor xs, ts, adj, x_final;
  };
  Adjoint adjoint(const torch::Tensor& s, const torch::Tensor& x0, const torch::Tensor& eps);
  // Step 5's loss at those states (with the fine flow's gradient).
  torch::Tensor adjoint_loss(const torch::Tensor& s, const Adjoint& a);
  // σ(t) of the memoryless schedule for T steps.
  static double sigma(double t, int64_t steps);

 private:
  VectorField& base_field();
  int64_t noise_dim() const;  // per candidate: D, or 2·D with an edit policy
  torch::optim::Adam bc_opt_;
  std::unique_ptr<torch::optim::Adam> one_step_opt_, edit_opt_;
};

}  // namespace otql
