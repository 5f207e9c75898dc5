// Pieces shared by the Q-learning agents (otql, fql, qc, ewfm, dsrl), so that they differ
// only in their algorithm: the chunked TD target and critic step, best-of-N sampling from a
// flow ranked by a critic, the value/advantage estimate, and freezing a module's parameters.
#pragma once

#include "agents/flow_bc.h"
#include "otql/nn/critic.h"

namespace otql {

// y = R + γ^k·m·(mean_k Q̄_k − ρ·std_k Q̄_k)(s′, a′)  (OTQL eq. 6; k = valid chunk length,
// m = 0 after a terminal). Computed without gradient. s_next normalized. `fused`: Q̄ through
// the fused CPU forward (FastCritic) where it can run, as for the sampling below.
torch::Tensor td_target(CriticEnsemble& target, const ChunkBatch& b, const torch::Tensor& s_next,
                        const torch::Tensor& a_next, double rho, bool fused = false);

// One step on L_Q = Σ_k mean_j (Q_k(s_j, a_j) − y_j)²; returns {critic_loss, q_mean}. `fused`:
// the gradients through the fused CPU backward (otql/nn/fast_backward.h) where it can run.
Metrics critic_step(CriticEnsemble& critic, torch::optim::Optimizer& opt, const torch::Tensor& s,
                    const torch::Tensor& actions, const torch::Tensor& y, bool fused = false);

// The no-grad sampling below runs through the fused CPU forward (otql/nn/fast_forward.h) when
// `fused` is set and it can run there (CPU tensors, an MLP vector field): a fresh snapshot of
// the weights per call, since they change every update; the noise is drawn as LibTorch's path
// draws it, so both give the same samples to float rounding (tested). LibTorch's path otherwise.

// N flow samples per state (Euler, nfe steps), the one with the highest mean_k Q kept.
// n = 1 returns the flow's sample. No gradient. c normalized [B, do] → [B, H·da].
torch::Tensor best_of_n(FlowPolicy& policy, CriticEnsemble& critic, const torch::Tensor& c, int64_t n, int64_t nfe,
                        bool fused = false);
// The same from given noise z [B·n, H·da] (candidate j of state b in row b·n + j).
torch::Tensor best_of_n_from(FlowPolicy& policy, CriticEnsemble& critic, const torch::Tensor& c, const torch::Tensor& z,
                             int64_t n, int64_t nfe, bool fused = false);

// Among n candidate chunks per state (row b·n + j of `a`, c_rep the states repeated alike),
// the one of highest mean_k Q_k (qam's best-of-n). No gradient. n = 1 returns a.
torch::Tensor pick_best(CriticEnsemble& critic, const torch::Tensor& c_rep, const torch::Tensor& a, int64_t n);

// Euler with nfe steps from given noise z [B, H·da] through `field` (the policy's own or an
// EMA copy's), clipped to ±clip_value when `clip`. No gradient.
torch::Tensor integrate_noise(VectorField& field, const FlowConfig& cfg, const torch::Tensor& z, const torch::Tensor& c,
                              int64_t nfe, bool clip, double clip_value, bool fused = false);

// A_j = mean_k Q_k(s_j, a_j) − V̂(s_j), V̂(s) = mean over kv samples â ~ π_θ(·|s) of
// mean_k Q_k(s, â). No gradient. Also returns mean V̂ (a diagnostic). `fused`: the samples and
// both critic evaluations through the fused CPU forward.
std::pair<torch::Tensor, double> advantage(CriticEnsemble& critic, FlowPolicy& policy, const torch::Tensor& s,
                                           const torch::Tensor& actions, int64_t kv, int64_t nfe, bool fused = false);

// The plain CFM coupling (noise and data paired at random), for the BC flows of the baselines.
CouplingConfig independent_coupling();

// Parameters of `m` excluded from autograd while alive: gradients still flow through the
// module to its inputs (e.g. the action in an actor loss), the module's own get none.
class FrozenParameters {
 public:
  explicit FrozenParameters(torch::nn::Module& m);
  ~FrozenParameters();

 private:
  std::vector<torch::Tensor> params_;
};

}  // namespace otql
