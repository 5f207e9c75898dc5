// A tanh-squashed diagonal Gaussian whose parameters an MLP gives: x → [μ, log σ] (log σ
// clamped to [log_std_min, 2]; −20 as qam's Normal, −5 as OGBench's GCActor), u ~ N(μ, σ²),
// w̃ = tanh u. The form of qam's TanhNormal
// (utils/networks.py:129-177 at f93efd2), shared by DSRL's noise policy and the edit policy of
// FEdit and QAM-E. Plain functions over the MLP, so that the modules keep their checkpoint names.
#pragma once

#include "otql/nn/mlp.h"

namespace otql {

struct TanhGaussianSample {
  torch::Tensor value;     // w̃ = tanh u in (−1, 1) [B, D]
  torch::Tensor log_prob;  // log π̃(w̃ | x) [B]: the density of w̃ (the change of variables from u)
};

// μ and the clamped log σ.
std::pair<torch::Tensor, torch::Tensor> tanh_gaussian_params(MLP& net, const torch::Tensor& x, double log_std_min = -20);
// log π̃(tanh u | x) for a given pre-tanh u.
torch::Tensor tanh_gaussian_log_prob(MLP& net, const torch::Tensor& x, const torch::Tensor& u, double log_std_min = -20);
// A reparameterized sample (gradients reach the MLP) and its log density.
TanhGaussianSample tanh_gaussian_sample(MLP& net, const torch::Tensor& x, double log_std_min = -20);
// tanh(μ + σ·ε) for a given standard normal ε (no log density): what acting from given noise uses.
torch::Tensor tanh_gaussian_from_noise(MLP& net, const torch::Tensor& x, const torch::Tensor& eps, double log_std_min = -20);

}  // namespace otql
