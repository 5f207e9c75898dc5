#include "otql/nn/losses.h"

#include <cmath>

namespace otql {

void check_finite(const torch::Tensor& x, const std::string& what) {
  if (!torch::isfinite(x).all().item<bool>()) throw NumericalError(what + " is NaN or Inf");
}

torch::Tensor cfm_loss(VectorField& field, const torch::Tensor& z, const torch::Tensor& a, const torch::Tensor& c,
                       const torch::Tensor& t, const torch::Tensor& weights, const torch::Tensor& dim_mask) {
  auto tt = t.reshape({-1, 1});
  auto xt = tt * a + (1 - tt) * z;
  auto sq = (field->forward(t, xt, c) - (a - z)).pow(2);
  auto err = (dim_mask.defined() ? sq * dim_mask : sq).sum(1);
  return weights.defined() ? (weights * err).mean() : err.mean();
}

torch::Tensor ewfm_weights(const torch::Tensor& advantage, double lambda, double w_max) {
  auto logw = torch::clamp_max(lambda * advantage, std::log(w_max));
  // w / mean(w) = exp(logw − logmeanexp(logw)): shift-invariant, so e^{±1e4} is harmless.
  const double logn = std::log(double(advantage.numel()));
  return torch::exp(logw - (torch::logsumexp(logw, 0) - logn));
}

}  // namespace otql
