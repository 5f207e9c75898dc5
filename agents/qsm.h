// QSM, Q-score matching (Psenka et al. 2024), and DAC (Fang et al. 2025), as qam implements both
// in one diffusion agent (agents/dcgql.py at f93efd2; the paper's Table 1 runs QSM). A DDPM actor
// ε̂(s, x, t) over T = diffusion_steps (a VP β-schedule, β_0 = 0, ᾱ_t = Π(1 − β)), a critic
// ensemble with an EMA target, one gradient step on everything per update (qam: one Adam,
// global-norm clip 1; here one per network, each clipped):
//   1. critic:  a′ = sample(s′), y = R + γ^h·m·(mean − ρ·std)_k Q̄_k(s′, a′) (dcgql.py:36-51)
//   2. actor:   t ~ U{1..T}, ε ~ N(0, I), x_t = √ᾱ_t·a + √(1 − ᾱ_t)·ε (dcgql.py:53-68);
//               L_BC = mean_b mean_d (ε − ε̂(s, x_t, t))²;
//               qsm: L_A = mean_b mean_d (−inv_temp·∇_x mean_k Q̄_k(s, x_t) − ε̂)²  (dcgql.py:83)
//               dac: L_A = mean_b mean_d √(1 − ᾱ_t)·∇_x mean_k Q̄_k(s, x_t)·ε̂       (dcgql.py:85)
//               L = alpha·L_BC + L_A, rows masked by the whole chunk's validity (qam writes
//               `x ** valid`, which has the same gradient as `x * valid`)
//   3. target:  Q̄ ← EMA of Q (τ; dcgql.py:170)
// sample(s): x_T ~ N(0, I); for t = T … 1: x̂_0 = (x − √(1 − ᾱ_t)·ε̂)/√ᾱ_t; with
// clip_sampler_before: x = posterior mean from clip(x̂_0) (√ᾱ_{t−1}β_t·x̂_0 + √α_t(1 − ᾱ_{t−1})·x)
// /(1 − ᾱ_t), else x = x̂_0; x += [t > 1]·√β_t·z; with clip_sampler_after: clip (dcgql.py:91-124).
// No best-of-N (dcgql's sample_actions has none). The actor: learnable Fourier features of t
// (time_dim, kernel ~ N(0, 0.2²)) → an MLP (mish) → cond; [x, s, cond] → an MLP (mish) → ε̂
// (dcgql.py:209-225, utils/diffusion.py). act_from_noise takes [E, 1, T·D] (x_T, then the
// T − 1 step noises), so export and serve refuse it.
#pragma once

#include "agents/actor_critic.h"
#include "otql/nn/mlp.h"

namespace otql {

struct QSMConfig {
  std::string actor_loss = "qsm";    // qsm | dac (dcgql.py:303 actor_loss_type)
  int64_t diffusion_steps = 10;      // T (dcgql.py:296)
  int64_t time_dim = 64;             // Fourier features of t (297)
  std::string beta_schedule = "vp";  // vp | linear | cosine (298; utils/diffusion.py)
  std::vector<int64_t> actor_hidden{256, 256, 256};  // qam: 4×512 (281)
  bool actor_layer_norm = false;     // (282)
  double inv_temp = 1.0;             // (307; reproduce.py:193-205 QSM: 10 puzzle-3x3, 1 cube-double, 3 scene)
  double alpha = 0.0;                // the BC weight (308; reproduce.py:193-205 QSM: 30 puzzle-3x3, 10 cube-double)
  bool clip_sampler_before = false;  // (304; DAC: true, reproduce.py:206-218)
  bool clip_sampler_after = true;    // (306 default false; reproduce.py sets true for every QSM run)
  bool target_critic_grad = true;    // ∇Q̄ of the target critic (311)
  double grad_clip = 1.0;            // (312)
  CriticConfig critic;
  double actor_lr = 3e-4, critic_lr = 3e-4;
  bool fast_sampling = true;         // the target critic's no-grad forward through the fused CPU forward
  bool fast_gradients = true;        // the critic's gradients through the fused CPU backward

  template <class V>
  void visit(V& v) {
    v("actor_loss", actor_loss, one_of({"qsm", "dac"}));
    v("diffusion_steps", diffusion_steps, at_least(1));
    v("time_dim", time_dim, even_at_least(2));
    v("beta_schedule", beta_schedule, one_of({"vp", "linear", "cosine"}));
    v("actor_hidden", actor_hidden, at_least(1));
    v("actor_layer_norm", actor_layer_norm);
    v("inv_temp", inv_temp, at_least(0));
    v("alpha", alpha, at_least(0));
    v("clip_sampler_before", clip_sampler_before);
    v("clip_sampler_after", clip_sampler_after);
    v("target_critic_grad", target_critic_grad);
    v("grad_clip", grad_clip, at_least(0));
    v.section("critic", critic);
    v("actor_lr", actor_lr, positive());
    v("critic_lr", critic_lr, positive());
    v("fast_sampling", fast_sampling);
    v("fast_gradients", fast_gradients);
  }
};
// The preset `dac` (reproduce.py's DAC): its loss, the clip before each step and not after, alpha 1.
struct DACConfig : QSMConfig {
  DACConfig() {
    actor_loss = "dac";
    clip_sampler_before = true, clip_sampler_after = false;
    alpha = 1.0;
  }
};

// β_1 … β_T of a schedule (utils/diffusion.py), for tests and the agent.
std::vector<double> diffusion_betas(const std::string& schedule, int64_t steps);

// ε̂(s, x, t): the DDPM network of utils/diffusion.py.
class DDPMNetImpl : public torch::nn::Module {
 public:
  DDPMNetImpl(int64_t obs_dim, int64_t chunk_dim, const QSMConfig& cfg);
  torch::Tensor forward(const torch::Tensor& s, const torch::Tensor& x, const torch::Tensor& t);  // t [B, 1] float
  torch::Tensor kernel;  // [time_dim/2, 1]
  MLP cond{nullptr}, reverse{nullptr};
};
TORCH_MODULE(DDPMNet);

class QSMModelImpl : public torch::nn::Module {
 public:
  QSMModelImpl(const AgentContext& ctx, const QSMConfig& cfg);
  ObsNormalizer normalizer{nullptr};
  DDPMNet actor{nullptr};
  CriticEnsemble critic{nullptr}, target_critic{nullptr};
  int64_t chunk_dim = 0;
};
TORCH_MODULE(QSMModel);

class QSMAgent : public Agent {
 public:
  QSMAgent(const QSMConfig& cfg, const AgentContext& ctx);
  Metrics update(const ChunkBatch& batch) override;
  torch::Tensor act(const torch::Tensor& obs) override;
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  int64_t nfe_per_chunk() const override { return cfg_.diffusion_steps; }
  torch::nn::Module& model() override { return *model_; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&actor_opt_, &critic_opt_}; }
  QSMModel& net() { return model_; }

  // The sampler from x_T and the step noises z [T − 1, B, D] (z[k] for t = T − k > 1); s normalized. No gradient.
  torch::Tensor sample(const torch::Tensor& s, const torch::Tensor& x_T, const torch::Tensor& z);
  // Step 2's losses at given t (int64 [B] in 1..T) and ε, s normalized (tests check them).
  struct ActorTerms {
    torch::Tensor bc, actor, total;
  };
  ActorTerms actor_terms(const ChunkBatch& b, const torch::Tensor& s, const torch::Tensor& t, const torch::Tensor& eps);
  const std::vector<double>& alpha_hats() const { return alpha_hat_; }

 private:
  QSMConfig cfg_;
  QSMModel model_;
  std::vector<double> beta_, alpha_, alpha_hat_;  // index 0 .. T, β_0 = 0
  torch::optim::Adam actor_opt_, critic_opt_;
};

}  // namespace otql
