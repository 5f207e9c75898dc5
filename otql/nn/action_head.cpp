#include "otql/nn/action_head.h"

#include <torch/script.h>

#include <cmath>
#include <fstream>
#include <limits>
#include <stdexcept>

namespace otql {

namespace {
torch::jit::Module& as_jit_module(const std::shared_ptr<void>& p) { return *static_cast<torch::jit::Module*>(p.get()); }

// The TorchScript interpreter's errors carry both tracebacks; their last line is the cause.
std::string last_line(const std::string& what) {
  auto end = what.find_last_not_of(" \n");
  if (end == std::string::npos) return what;
  const auto begin = what.rfind('\n', end);
  return what.substr(begin == std::string::npos ? 0 : begin + 1, end + 1 - (begin == std::string::npos ? 0 : begin + 1));
}
}  // namespace

FrozenBackbone::FrozenBackbone(const ActionHeadConfig& cfg, int64_t obs_dim, const std::string& key)
    : path_(cfg.backbone) {
  if (path_.empty() && cfg.token_dim > 0) {  // none: the observation as tokens of token_dim values
    if (obs_dim % cfg.token_dim != 0)
      throw std::invalid_argument(key + ".token_dim: " + std::to_string(cfg.token_dim) +
                                  " does not divide the observation size " + std::to_string(obs_dim));
    tokens_ = obs_dim / cfg.token_dim, token_dim_ = cfg.token_dim;
    return;
  }
  if (path_.empty()) {  // none: the observation as prefix_tokens equal tokens
    if (obs_dim % cfg.prefix_tokens != 0)
      throw std::invalid_argument(key + ".prefix_tokens: " + std::to_string(cfg.prefix_tokens) +
                                  " does not divide the observation size " + std::to_string(obs_dim));
    tokens_ = cfg.prefix_tokens, token_dim_ = obs_dim / cfg.prefix_tokens;
    return;
  }
  const std::string where = key + ".backbone: " + path_;
  if (!std::ifstream(path_).good()) throw std::invalid_argument(where + ": cannot open the file");
  try {
    auto m = std::make_shared<torch::jit::Module>(torch::jit::load(path_, torch::kCPU));
    m->eval();
    for (auto p : m->parameters()) p.requires_grad_(false);
    module_ = m;
  } catch (const c10::Error& e) {
    throw std::invalid_argument(where + ": not a TorchScript module: " + last_line(e.what_without_backtrace()));
  }
  torch::Tensor probe;
  try {
    probe = forward(torch::zeros({1, obs_dim}));
  } catch (const std::invalid_argument& e) {  // the shape check below, named by its key here
    throw std::invalid_argument(where + ": " + std::string(e.what()).substr(std::string("backbone " + path_ + ": ").size()));
  } catch (const std::exception& e) {
    throw std::invalid_argument(where + ": fails on an observation of size " + std::to_string(obs_dim) + ": " +
                                last_line(e.what()));
  }
  tokens_ = probe.size(1), token_dim_ = probe.size(2);
}

torch::Tensor FrozenBackbone::forward(const torch::Tensor& obs) const {
  if (!module_) return obs.reshape({obs.size(0), tokens_, token_dim_});
  torch::NoGradGuard g;
  auto& m = as_jit_module(module_);
  // The module follows the observation's device (moved once, on first use there).
  const auto dev = obs.device();
  bool moved = false;
  for (const auto& p : m.parameters()) {
    moved = p.device() != dev;
    break;
  }
  if (moved) m.to(dev);
  auto out = m.forward({obs}).toTensor();
  if (out.dim() == 2) out = out.unsqueeze(1);
  if (out.dim() != 3 || out.size(0) != obs.size(0))
    throw std::invalid_argument("backbone " + path_ + ": output of shape " + c10::str(out.sizes()) +
                                ", expected [B, T, d] or [B, d] for B = " + std::to_string(obs.size(0)));
  return out.to(obs.dtype()).detach();
}

ActionHeadImpl::ActionHeadImpl(int64_t horizon, int64_t act_dim, int64_t obs_dim, const ActionHeadConfig& cfg,
                               const std::string& key)
    : horizon_(horizon), act_dim_(act_dim), cfg_(cfg), backbone_(cfg, obs_dim, key) {
  const int64_t d = cfg.d_model;
  if (d % cfg.heads != 0)
    throw std::invalid_argument(key + ".heads: " + std::to_string(cfg.heads) + " does not divide d_model " +
                                std::to_string(d));
  if (d % 2) throw std::invalid_argument(key + ".d_model must be even (sin/cos time features)");
  embed_action_ = register_module("embed_action", torch::nn::Linear(act_dim, d));
  time_in_ = register_module("time_in", torch::nn::Linear(2 * d, d));
  time_out_ = register_module("time_out", torch::nn::Linear(d, d));
  position_ = register_parameter("position", 0.02 * torch::randn({horizon, d}));
  // Periods from 4e-3 to 4 on a log scale (as π0/SmolVLA embed the flow time).
  freqs_ = register_buffer("freqs", 2 * M_PI / (4e-3 * torch::pow(1e3, torch::linspace(0, 1, d / 2))));
  const int64_t dp = backbone_.token_dim();
  for (int64_t l = 0; l < cfg.layers; ++l) {
    const bool cross = l % 2 == 0;
    const std::string n = std::to_string(l);
    Attention a;
    a.norm = register_module("norm" + n, torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
    a.q = register_module("q" + n, torch::nn::Linear(d, d));
    a.k = register_module("k" + n, torch::nn::Linear(cross ? dp : d, d));
    a.v = register_module("v" + n, torch::nn::Linear(cross ? dp : d, d));
    a.o = register_module("o" + n, torch::nn::Linear(d, d));
    attn_.push_back(a);
    mlp_norm_.push_back(register_module("mlp_norm" + n, torch::nn::LayerNorm(torch::nn::LayerNormOptions({d}))));
    mlp_in_.push_back(register_module("mlp_in" + n, torch::nn::Linear(d, cfg.mlp_ratio * d)));
    mlp_out_.push_back(register_module("mlp_out" + n, torch::nn::Linear(cfg.mlp_ratio * d, d)));
  }
  final_norm_ = register_module("final_norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
  out_ = register_module("out", torch::nn::Linear(d, act_dim));
}

torch::Tensor ActionHeadImpl::time_embedding(const torch::Tensor& t) const {
  auto arg = t.reshape({-1, 1}) * freqs_.unsqueeze(0);
  return torch::cat({torch::sin(arg), torch::cos(arg)}, 1);  // [B, d]
}

torch::Tensor ActionHeadImpl::split_heads(const torch::Tensor& y) const {
  const int64_t nh = cfg_.heads;
  return y.view({y.size(0), y.size(1), nh, cfg_.d_model / nh}).transpose(1, 2);
}

// Multi-head scaled dot-product attention of x [B, H, d] over keys/values k, v [B, nh, S, dh].
torch::Tensor ActionHeadImpl::attend(Attention& a, const torch::Tensor& x, const torch::Tensor& k,
                                     const torch::Tensor& v, bool causal) {
  const int64_t B = x.size(0), H = x.size(1), dh = cfg_.d_model / cfg_.heads;
  auto q = split_heads(a.q->forward(x));
  auto scores = torch::matmul(q, k.transpose(-2, -1)).mul_(1.0 / std::sqrt(double(dh)));  // [B, nh, H, S]
  if (causal) {
    if (!causal_mask_.defined() || causal_mask_.device() != x.device())
      causal_mask_ = torch::ones({H, H}, torch::TensorOptions().dtype(torch::kBool).device(x.device())).triu(1);
    scores = scores.masked_fill(causal_mask_, -std::numeric_limits<float>::infinity());
  }
  auto y = torch::matmul(torch::softmax(scores, -1), v);  // [B, nh, H, dh]
  return a.o->forward(y.transpose(1, 2).reshape({B, H, cfg_.d_model}));
}

ActionHeadImpl::PrefixCache ActionHeadImpl::prefix_cache(const torch::Tensor& obs) {
  auto prefix = backbone_.forward(obs);  // [B, T, dp], no gradient
  PrefixCache c;
  for (size_t l = 0; l < attn_.size(); l += 2) {
    c.k.push_back(split_heads(attn_[l].k->forward(prefix)));
    c.v.push_back(split_heads(attn_[l].v->forward(prefix)));
  }
  return c;
}

torch::Tensor ActionHeadImpl::forward(const torch::Tensor& t, const torch::Tensor& x, const torch::Tensor& obs) {
  return forward_cached(t, x, prefix_cache(obs));
}

torch::Tensor ActionHeadImpl::forward_cached(const torch::Tensor& t, const torch::Tensor& x, const PrefixCache& cache) {
  const int64_t B = x.size(0), d = cfg_.d_model;
  TORCH_CHECK(x.size(1) == horizon_ * act_dim_, "ActionHead: chunk of size ", horizon_ * act_dim_, " expected");
  TORCH_CHECK(cache.k.size() == (attn_.size() + 1) / 2, "ActionHead: a prefix cache of another head");
  auto a = embed_action_->forward(x.view({B, horizon_, act_dim_}));                        // [B, H, d]
  auto te = time_embedding(t).to(x.dtype()).unsqueeze(1).expand({B, horizon_, d});         // [B, H, d]
  auto h = time_out_->forward(torch::silu(time_in_->forward(torch::cat({a, te}, 2)))) + position_;
  for (size_t l = 0; l < attn_.size(); ++l) {
    const bool cross = l % 2 == 0;
    auto n = attn_[l].norm->forward(h);
    if (cross) {
      h = h + attend(attn_[l], n, cache.k[l / 2], cache.v[l / 2], false);
    } else {
      h = h + attend(attn_[l], n, split_heads(attn_[l].k->forward(n)), split_heads(attn_[l].v->forward(n)), cfg_.causal);
    }
    h = h + mlp_out_[l]->forward(torch::gelu(mlp_in_[l]->forward(mlp_norm_[l]->forward(h))));
  }
  return out_->forward(final_norm_->forward(h)).reshape({B, horizon_ * act_dim_});
}

int64_t ActionHeadImpl::macs_per_sample() const {
  const int64_t H = horizon_, d = cfg_.d_model, T = backbone_.tokens(), dp = backbone_.token_dim();
  int64_t m = H * (act_dim_ * d + 2 * d * d + d * d) + H * d * act_dim_;  // embedding and output
  for (size_t l = 0; l < attn_.size(); ++l) {
    const bool cross = l % 2 == 0;
    const int64_t S = cross ? T : H, dk = cross ? dp : d;
    m += H * d * d * 2 + S * dk * d * 2 + 2 * H * S * d;  // q, o; k, v; scores and mixing
    m += 2 * H * d * cfg_.mlp_ratio * d;
  }
  return m;
}

}  // namespace otql
