#include "otql/nn/flow.h"

#include <cmath>
#include <stdexcept>

namespace otql {

VectorFieldImpl::VectorFieldImpl(int64_t x_dim, int64_t cond_dim, const FlowConfig& cfg, int64_t horizon)
    : x_dim_(x_dim), cond_dim_(cond_dim), fourier_(cfg.time_features == "fourier") {
  if (fourier_ && cfg.fourier_dim % 2) throw std::invalid_argument("flow.fourier_dim must be even");
  time_dim_ = fourier_ ? cfg.fourier_dim : 1;
  // Integer frequencies 1..K/2: periodic features that separate t in [0,1] without aliasing.
  freqs_ = register_buffer("freqs", torch::arange(1, time_dim_ / 2 + 1, torch::kFloat) * (2 * M_PI));
  mlp_opt_ = MLPOptions{x_dim + time_dim_ + cond_dim, x_dim, cfg.hidden, cfg.activation, cfg.layer_norm};
  if (cfg.architecture == "action_head") {
    if (cond_dim == 0) throw std::invalid_argument("flow.architecture: action_head needs a condition (observation)");
    if (horizon < 1 || x_dim % horizon != 0)
      throw std::invalid_argument("flow.architecture: action_head: chunk size " + std::to_string(x_dim) +
                                  " is not a multiple of the horizon " + std::to_string(horizon));
    head_ = register_module("head", ActionHead(horizon, x_dim / horizon, cond_dim, cfg.head));
  } else {
    mlp_ = register_module("mlp", MLP(mlp_opt_));
  }
}

int64_t VectorFieldImpl::macs_per_sample() const { return head_ ? head_->macs_per_sample() : mlp_macs(mlp_opt_); }

torch::Tensor VectorFieldImpl::time_embedding(const torch::Tensor& t) const {
  auto tt = t.reshape({-1, 1});
  if (!fourier_) return tt;
  auto arg = tt * freqs_.unsqueeze(0);
  return torch::cat({torch::sin(arg), torch::cos(arg)}, 1);
}

torch::Tensor VectorFieldImpl::forward(const torch::Tensor& t, const torch::Tensor& x, const torch::Tensor& c) {
  if (head_) return head_->forward(t, x, c);
  return mlp_->forward(mlp_input(t, x, c));
}

torch::Tensor VectorFieldImpl::mlp_input(const torch::Tensor& t, const torch::Tensor& x, const torch::Tensor& c) const {
  std::vector<torch::Tensor> parts{x, time_embedding(t).to(x.dtype())};
  if (cond_dim_ > 0) {
    TORCH_CHECK(c.defined() && c.size(-1) == cond_dim_, "VectorField: condition of size ", cond_dim_, " expected");
    parts.push_back(c);
  }
  return torch::cat(parts, 1);
}

torch::Tensor euler_sample(VectorField& field, const torch::Tensor& z, const torch::Tensor& c, int64_t nfe, bool clip,
                           double clip_value) {
  TORCH_CHECK(nfe >= 1, "euler_sample: nfe must be >= 1");
  auto x = z;
  const double dt = 1.0 / double(nfe);
  if (auto* head = field->head()) {
    const auto cache = head->prefix_cache(c);
    auto t = torch::empty({z.size(0)}, z.options());
    for (int64_t k = 0; k < nfe; ++k) {
      t.fill_(double(k) * dt);
      x = x + dt * head->forward_cached(t, x, cache);
    }
    return clip ? x.clamp(-clip_value, clip_value) : x;
  }
  for (int64_t k = 0; k < nfe; ++k) {
    auto t = torch::full({z.size(0)}, double(k) * dt, z.options());
    x = x + dt * field->forward(t, x, c);
  }
  return clip ? x.clamp(-clip_value, clip_value) : x;
}

}  // namespace otql
