#include "otql/nn/mlp.h"

#include <stdexcept>

namespace otql {

torch::nn::AnyModule make_activation(const std::string& name) {
  if (name == "gelu") return torch::nn::AnyModule(torch::nn::GELU());
  if (name == "relu") return torch::nn::AnyModule(torch::nn::ReLU());
  if (name == "silu") return torch::nn::AnyModule(torch::nn::SiLU());
  if (name == "tanh") return torch::nn::AnyModule(torch::nn::Tanh());
  if (name == "mish") return torch::nn::AnyModule(torch::nn::Mish());
  throw std::invalid_argument("unknown activation '" + name + "' (known: gelu, relu, silu, tanh, mish)");
}

torch::Tensor apply_activation(const std::string& name, const torch::Tensor& x) {
  if (name == "gelu") return torch::gelu(x);
  if (name == "relu") return torch::relu(x);
  if (name == "silu") return torch::silu(x);
  if (name == "tanh") return torch::tanh(x);
  if (name == "mish") return torch::mish(x);
  throw std::invalid_argument("unknown activation '" + name + "' (known: gelu, relu, silu, tanh, mish)");
}

MLPImpl::MLPImpl(const MLPOptions& opt) {
  if (opt.in <= 0 || opt.out <= 0) throw std::invalid_argument("MLP: input and output sizes must be positive");
  net_ = torch::nn::Sequential();
  int64_t prev = opt.in;
  for (int64_t h : opt.hidden) {
    auto lin = torch::nn::Linear(prev, h);
    torch::nn::init::xavier_uniform_(lin->weight);
    torch::nn::init::zeros_(lin->bias);
    net_->push_back(lin);
    net_->push_back(make_activation(opt.activation));
    if (opt.layer_norm) net_->push_back(torch::nn::LayerNorm(torch::nn::LayerNormOptions({h})));
    prev = h;
  }
  auto last = torch::nn::Linear(prev, opt.out);
  torch::nn::init::xavier_uniform_(last->weight);
  torch::nn::init::zeros_(last->bias);
  net_->push_back(last);
  register_module("net", net_);
}

torch::Tensor MLPImpl::forward(const torch::Tensor& x) { return net_->forward(x); }

int64_t mlp_macs(const MLPOptions& opt) {
  int64_t macs = 0, in = opt.in;
  for (int64_t h : opt.hidden) macs += in * h, in = h;
  return macs + in * opt.out;
}

}  // namespace otql
