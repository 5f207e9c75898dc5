#include "otql/nn/tanh_gaussian.h"

#include <cmath>

namespace otql {

std::pair<torch::Tensor, torch::Tensor> tanh_gaussian_params(MLP& net, const torch::Tensor& x, double log_std_min) {
  auto out = net->forward(x).chunk(2, 1);
  return {out[0], out[1].clamp(log_std_min, 2)};
}

namespace {
torch::Tensor log_prob_at(const torch::Tensor& mu, const torch::Tensor& log_std, const torch::Tensor& u) {
  auto gauss = (-0.5 * ((u - mu) / log_std.exp()).pow(2) - log_std - 0.5 * std::log(2 * M_PI)).sum(1);
  // log |dw̃/du| = log(1 − tanh²u), in the stable form 2·(log 2 − u − softplus(−2u)).
  auto log_det = (2 * (std::log(2.0) - u - torch::softplus(-2 * u))).sum(1);
  return gauss - log_det;
}
}  // namespace

torch::Tensor tanh_gaussian_log_prob(MLP& net, const torch::Tensor& x, const torch::Tensor& u, double log_std_min) {
  auto [mu, log_std] = tanh_gaussian_params(net, x, log_std_min);
  return log_prob_at(mu, log_std, u);
}

TanhGaussianSample tanh_gaussian_sample(MLP& net, const torch::Tensor& x, double log_std_min) {
  auto [mu, log_std] = tanh_gaussian_params(net, x, log_std_min);
  auto u = mu + log_std.exp() * torch::randn_like(mu);
  return {torch::tanh(u), log_prob_at(mu, log_std, u)};
}

torch::Tensor tanh_gaussian_from_noise(MLP& net, const torch::Tensor& x, const torch::Tensor& eps, double log_std_min) {
  auto [mu, log_std] = tanh_gaussian_params(net, x, log_std_min);
  return torch::tanh(mu + log_std.exp() * eps);
}

}  // namespace otql
