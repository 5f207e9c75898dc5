// Critic ensemble Q_φ: K critics on [s, flattened chunk] evaluated as one batched operation
// (weights [K, in, out], one baddbmm per layer: no per-head loops), optional LayerNorm,
// an EMA target, and the pessimistic target mean_k Q̄ − ρ·std_k Q̄ (OTQL paper eq. 6).
#pragma once

#include <torch/torch.h>

#include <cmath>
#include <string>
#include <vector>

#include "otql/core/config.h"

namespace otql {

struct CriticConfig {
  int64_t num_critics = 2;  // K
  std::vector<int64_t> hidden{256, 256, 256, 256};
  std::string activation = "gelu";
  bool layer_norm = true;
  double tau = 0.005;  // EMA rate of the target
  double rho = 0.0;    // pessimism: mean − ρ·std (ρ = 0: the mean)
  // std: mean − ρ·std_k Q̄, qam's (agents/*.py, q_agg "mean" − rho·std) and the default;
  // std_over_sqrt_k: mean − ρ·std_k Q̄/√K, the OTQL paper's eq. (6) read literally
  // (γ/K·(ΣQ̄ − ρ·√Σ(Q̄ − mean)²)), i.e. √K times less pessimistic.
  std::string pessimism = "std";
  double target_rho() const { return pessimism == "std_over_sqrt_k" ? rho / std::sqrt(double(num_critics)) : rho; }

  template <class V>
  void visit(V& v) {
    v("num_critics", num_critics, at_least(1));
    v("hidden", hidden, at_least(1));
    v("activation", activation, one_of({"gelu", "relu", "silu", "tanh"}));
    v("layer_norm", layer_norm);
    v("tau", tau, in_range(0, 1));
    v("rho", rho, at_least(0));
    v("pessimism", pessimism, one_of({"std", "std_over_sqrt_k"}));
  }
};

// K independent linear layers applied at once: x [K, B, in] → [K, B, out].
class EnsembleLinearImpl : public torch::nn::Module {
 public:
  EnsembleLinearImpl(int64_t k, int64_t in, int64_t out);
  torch::Tensor forward(const torch::Tensor& x);
  torch::Tensor weight, bias;  // [K, in, out], [K, 1, out]
};
TORCH_MODULE(EnsembleLinear);

class CriticEnsembleImpl : public torch::nn::Module {
 public:
  CriticEnsembleImpl(int64_t obs_dim, int64_t chunk_dim, const CriticConfig& cfg);
  // obs [B, do], chunk [B, H·da] → Q [K, B]
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& chunk);
  int64_t num_critics() const { return k_; }
  const std::string& activation() const { return activation_; }
  bool layer_norm() const { return layer_norm_; }  // without affine parameters
  const std::vector<EnsembleLinear>& layers() const { return layers_; }
  int64_t macs_per_sample() const;  // multiply-accumulates of all K heads for one sample

 private:
  int64_t k_;
  std::string activation_;
  bool layer_norm_;
  std::vector<EnsembleLinear> layers_;
  std::vector<int64_t> widths_;
};
TORCH_MODULE(CriticEnsemble);

// mean_k q − ρ·std_k q over the first dimension (population std), [K, B] → [B].
torch::Tensor pessimistic_value(const torch::Tensor& q, double rho);

// target ← (1 − τ)·target + τ·online, parameters and buffers alike.
void ema_update(torch::nn::Module& target, const torch::nn::Module& online, double tau);

// Copies online's parameters and buffers into target (same architecture).
void hard_update(torch::nn::Module& target, const torch::nn::Module& online);

}  // namespace otql
