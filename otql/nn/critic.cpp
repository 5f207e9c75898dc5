#include "otql/nn/critic.h"

#include <cmath>
#include <optional>
#include <stdexcept>

#include "otql/core/machine.h"
#include "otql/nn/mlp.h"

namespace otql {

EnsembleLinearImpl::EnsembleLinearImpl(int64_t k, int64_t in, int64_t out) {
  // Glorot-uniform per head, zero bias.
  const double a = std::sqrt(6.0 / double(in + out));
  weight = register_parameter("weight", torch::empty({k, in, out}).uniform_(-a, a));
  bias = register_parameter("bias", torch::zeros({k, 1, out}));
}

torch::Tensor EnsembleLinearImpl::forward(const torch::Tensor& x) { return torch::baddbmm(bias, x, weight); }

CriticEnsembleImpl::CriticEnsembleImpl(int64_t obs_dim, int64_t chunk_dim, const CriticConfig& cfg)
    : k_(cfg.num_critics), activation_(cfg.activation), layer_norm_(cfg.layer_norm) {
  int64_t prev = obs_dim + chunk_dim;
  widths_.push_back(prev);
  for (size_t l = 0; l <= cfg.hidden.size(); ++l) {
    const int64_t out = l < cfg.hidden.size() ? cfg.hidden[l] : 1;
    layers_.push_back(register_module("layer" + std::to_string(l), EnsembleLinear(k_, prev, out)));
    widths_.push_back(out);
    prev = out;
  }
}

torch::Tensor CriticEnsembleImpl::forward(const torch::Tensor& obs, const torch::Tensor& chunk) {
  // One [B, in] input shared by all heads: expand (a view, no copy) to [K, B, in].
  auto x = torch::cat({obs, chunk}, 1).unsqueeze(0).expand({k_, obs.size(0), obs.size(1) + chunk.size(1)});
  for (size_t l = 0; l < layers_.size(); ++l) {
    x = layers_[l]->forward(x);
    if (l + 1 < layers_.size()) {
      x = apply_activation(activation_, x);
      if (layer_norm_) x = torch::layer_norm(x, {x.size(-1)});
    }
  }
  return x.squeeze(-1);
}

int64_t CriticEnsembleImpl::macs_per_sample() const {
  int64_t macs = 0;
  for (size_t l = 0; l + 1 < widths_.size(); ++l) macs += widths_[l] * widths_[l + 1];
  return macs * k_;
}

torch::Tensor pessimistic_value(const torch::Tensor& q, double rho) {
  auto mean = q.mean(0);
  if (rho == 0.0) return mean;
  return mean - rho * q.std(0, /*unbiased=*/false);
}

void ema_update(torch::nn::Module& target, const torch::nn::Module& online, double tau) {
  torch::NoGradGuard no_grad;
  auto tp = target.parameters(), op = online.parameters();
  if (tp.size() != op.size()) throw std::logic_error("ema_update: modules differ");
  // ~20 tensors of at most 256 × 256: on 2 threads each op's fork/join outweighed its work.
  std::optional<SerialThreads> serial;
  if (!tp.empty() && tp[0].is_cpu()) serial.emplace();
  for (size_t i = 0; i < tp.size(); ++i) tp[i].mul_(1 - tau).add_(op[i], tau);
  auto tb = target.buffers(), ob = online.buffers();
  for (size_t i = 0; i < tb.size() && i < ob.size(); ++i)
    if (tb[i].is_floating_point()) tb[i].mul_(1 - tau).add_(ob[i], tau);
}

void hard_update(torch::nn::Module& target, const torch::nn::Module& online) {
  torch::NoGradGuard no_grad;
  auto tp = target.parameters(), op = online.parameters();
  if (tp.size() != op.size()) throw std::logic_error("hard_update: modules differ");
  for (size_t i = 0; i < tp.size(); ++i) tp[i].copy_(op[i]);
  auto tb = target.buffers(), ob = online.buffers();
  for (size_t i = 0; i < tb.size() && i < ob.size(); ++i) tb[i].copy_(ob[i]);
}

}  // namespace otql
