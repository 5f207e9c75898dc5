// A SmolVLA-style action head: a small transformer (the "action expert") that predicts the
// flow-matching velocity of a whole action chunk, one token per chunk step, conditioned on
// prefix tokens from a frozen backbone. Layers alternate cross-attention to the prefix
// (even layers) with self-attention among the action tokens (odd layers; causal by default),
// each followed by an MLP, pre-LayerNorm and residual, as in SmolVLA's interleaved expert.
// An action token embeds its step's action and the flow time: [W_a x_h, sinusoid(t)] → MLP.
//
// The backbone maps the (normalized) observation to prefix tokens and is never trained:
// either none (the observation itself, split into `prefix_tokens` equal tokens) or a
// TorchScript module from a file (e.g. an exported vision-language encoder) returning
// [B, T, d] or [B, d], run without gradient, its parameters frozen and not saved with the
// policy (the file is the backbone).
#pragma once

#include <torch/torch.h>

#include <memory>
#include <string>
#include <vector>

#include "otql/core/config.h"

namespace otql {

struct ActionHeadConfig {
  int64_t d_model = 128;
  int64_t heads = 4;
  int64_t layers = 4;         // alternating cross- and self-attention, starting with cross
  int64_t mlp_ratio = 4;      // MLP width = mlp_ratio · d_model
  bool causal = true;         // self-attention: step h attends to steps ≤ h (SmolVLA)
  int64_t prefix_tokens = 1;  // backbone "none": the observation as this many equal tokens
  int64_t token_dim = 0;      // backbone "none": tokens of this many values instead (0: prefix_tokens)
  std::string backbone;       // empty: none; else a TorchScript file

  template <class V>
  void visit(V& v);
};

// The frozen backbone: observation [B, do] → prefix tokens [B, T, dp].
class FrozenBackbone {
 public:
  // Throws std::invalid_argument naming `key` and the file for a missing or unreadable
  // file, or for an output that is not [B, T, d] or [B, d] on a probe of `obs_dim` zeros.
  FrozenBackbone(const ActionHeadConfig& cfg, int64_t obs_dim, const std::string& key);
  torch::Tensor forward(const torch::Tensor& obs) const;  // no gradient
  int64_t tokens() const { return tokens_; }
  int64_t token_dim() const { return token_dim_; }
  const std::string& path() const { return path_; }

 private:
  std::string path_;
  std::shared_ptr<void> module_;  // torch::jit::Module (kept out of this header: jit headers are heavy)
  int64_t tokens_ = 1, token_dim_ = 0;
};

class ActionHeadImpl : public torch::nn::Module {
 public:
  // horizon × act_dim chunk; obs_dim: the observation the backbone reads.
  ActionHeadImpl(int64_t horizon, int64_t act_dim, int64_t obs_dim, const ActionHeadConfig& cfg,
                 const std::string& key = "agent.flow.head");
  // t [B] or [B,1]; x [B, H·da] (flattened chunk); obs [B, do] → velocity [B, H·da].
  torch::Tensor forward(const torch::Tensor& t, const torch::Tensor& x, const torch::Tensor& obs);
  // The prefix does not change within one action: its tokens' keys and values of every
  // cross-attention layer, computed once and reused by each Euler step (forward() is
  // forward_cached(t, x, prefix_cache(obs)), so both give the same numbers).
  struct PrefixCache {
    std::vector<torch::Tensor> k, v;  // per cross layer: [B, heads, T, d_model / heads]
  };
  PrefixCache prefix_cache(const torch::Tensor& obs);
  torch::Tensor forward_cached(const torch::Tensor& t, const torch::Tensor& x, const PrefixCache& cache);
  int64_t macs_per_sample() const;  // multiply-accumulates of one chunk's forward pass
  const FrozenBackbone& backbone() const { return backbone_; }

 private:
  struct Attention {
    torch::nn::Linear q{nullptr}, k{nullptr}, v{nullptr}, o{nullptr};
    torch::nn::LayerNorm norm{nullptr};
  };
  torch::Tensor attend(Attention& a, const torch::Tensor& x, const torch::Tensor& k, const torch::Tensor& v, bool causal);
  torch::Tensor split_heads(const torch::Tensor& y) const;  // [B, L, d] → [B, heads, L, d / heads]
  torch::Tensor time_embedding(const torch::Tensor& t) const;

  int64_t horizon_, act_dim_;
  ActionHeadConfig cfg_;
  FrozenBackbone backbone_;
  torch::nn::Linear embed_action_{nullptr}, time_in_{nullptr}, time_out_{nullptr}, out_{nullptr};
  torch::Tensor position_, freqs_;  // learned [H, d]; buffer: sinusoid frequencies
  std::vector<Attention> attn_;
  std::vector<torch::nn::LayerNorm> mlp_norm_;
  std::vector<torch::nn::Linear> mlp_in_, mlp_out_;
  torch::Tensor causal_mask_;  // [H, H] bool, true above the diagonal
  torch::nn::LayerNorm final_norm_{nullptr};
};
TORCH_MODULE(ActionHead);

template <class V>
void ActionHeadConfig::visit(V& v) {
  v("d_model", d_model, at_least(8));
  v("heads", heads, at_least(1));
  v("layers", layers, at_least(1));
  v("mlp_ratio", mlp_ratio, at_least(1));
  v("causal", causal);
  v("prefix_tokens", prefix_tokens, at_least(1));
  v("token_dim", token_dim, at_least(0));
  v("backbone", backbone, readable_file_or_empty());
}

}  // namespace otql
