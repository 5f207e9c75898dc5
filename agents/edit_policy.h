// The edit policy of EXPO as qam implements it (agents/fedit.py and qam.py's edit_scale branch
// at f93efd2), shared by FEdit and QAM-E. Given a state s and a base action chunk a (a flow's
// sample), a tanh Gaussian over [s, a] proposes an edit e ∈ (−1, 1)^D:
//   acting:  a_edit = clip(a + edit_scale·e, −1, 1)                      (fedit.py:167-169)
//   losses:  L_e = −mean_b mean_k Q_k(s, a_edit) + mean_b sg(α)·log π(e | s, a)
//            L_α = α·(H − H̄),  H = −mean_b sg(log π),  H̄ = −entropy_multiplier·D
//            the critic's parameters get no gradient (only the edit does) (fedit.py:68-88)
// α = exp(log α), log α starting at 0 (LogParam init 1.0; networks.py:94-102).
#pragma once

#include "agents/actor_critic.h"
#include "otql/nn/mlp.h"

namespace otql {

struct EditPolicyConfig {
  double scale = 0.2;                         // edit_scale (reproduce.py:89-101 FEDIT: 0.2 on puzzle-3x3 / cube-double / scene)
  std::vector<int64_t> hidden{256, 256, 256};  // qam: actor_hidden_dims 4×512, activate_final, then the heads
  double target_entropy_multiplier = 0.5;     // H̄ = −0.5·D (fedit.py:295 edit_target_entropy_multiplier)
  double lr = 3e-4;                           // qam: the shared lr
  template <class V>
  void visit(V& v) {
    v("scale", scale, at_least(0));
    v("hidden", hidden, at_least(1));
    v("target_entropy_multiplier", target_entropy_multiplier);
    v("lr", lr, positive());
  }
};

class EditPolicyImpl : public torch::nn::Module {
 public:
  EditPolicyImpl(int64_t obs_dim, int64_t chunk_dim, const EditPolicyConfig& cfg);
  // clip(a + scale·tanh(μ + σ·ε)) for a given standard normal ε [B, D]; no gradient. s normalized.
  torch::Tensor apply(const torch::Tensor& s, const torch::Tensor& a, const torch::Tensor& eps);
  struct Terms {
    torch::Tensor q, entropy, alpha, total;  // the three losses above and their sum
    double entropy_estimate = 0;             // H
  };
  // The losses at base actions a (no gradient into a), valued by `critic` (frozen here).
  Terms losses(CriticEnsemble& critic, const torch::Tensor& s, const torch::Tensor& a);
  MLP net{nullptr};  // [s, a] → [μ, log σ]
  torch::Tensor log_alpha;
  double scale, target_entropy;
};
TORCH_MODULE(EditPolicy);

}  // namespace otql
