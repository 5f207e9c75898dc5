// Flow policy core: a conditional vector field v_θ(t, x | c) and Euler integration from
// t = 0 (noise z) to t = 1 (data). Actions/chunks are flattened vectors (H × d).
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "otql/nn/action_head.h"
#include "otql/core/config.h"
#include "otql/nn/mlp.h"

namespace otql {

struct FlowConfig {
  std::string architecture = "mlp";        // mlp | action_head (otql/action_head.h)
  ActionHeadConfig head;                   // architecture: action_head
  std::vector<int64_t> hidden{256, 256, 256};
  std::string activation = "gelu";
  bool layer_norm = false;
  std::string time_features = "fourier";  // raw | fourier
  int64_t fourier_dim = 16;                // number of sin/cos features (even)
  int64_t nfe = 2;                         // Euler steps at sampling time
  bool clip = false;                       // clip samples to [−clip_value, clip_value]
  double clip_value = 1.0;

  template <class V>
  void visit(V& v);
};

// An MLP on [x, time features, c], or (architecture: action_head) a transformer with one
// token per chunk step (x_dim = horizon · action size) reading c through a frozen backbone.
class VectorFieldImpl : public torch::nn::Module {
 public:
  VectorFieldImpl(int64_t x_dim, int64_t cond_dim, const FlowConfig& cfg, int64_t horizon = 1);
  // t: [B] or [B,1] in [0,1]; x: [B,x_dim]; c: [B,cond_dim] (undefined if cond_dim == 0).
  torch::Tensor forward(const torch::Tensor& t, const torch::Tensor& x, const torch::Tensor& c = {});

  // Architecture mlp: the MLP's input [x, time features, c] (forward = mlp()->forward of it).
  torch::Tensor mlp_input(const torch::Tensor& t, const torch::Tensor& x, const torch::Tensor& c = {}) const;
  int64_t x_dim() const { return x_dim_; }
  int64_t cond_dim() const { return cond_dim_; }
  const MLPOptions& mlp_options() const { return mlp_opt_; }  // architecture mlp
  bool is_mlp() const { return !head_; }
  MLPImpl* mlp() const { return head_ ? nullptr : mlp_.ptr().get(); }  // its input: [x, time features, c]
  ActionHeadImpl* head() const { return head_ ? head_.ptr().get() : nullptr; }  // architecture action_head
  bool fourier_time() const { return fourier_; }  // time features [sin(t·freqs), cos(t·freqs)], else t
  const torch::Tensor& time_freqs() const { return freqs_; }
  int64_t macs_per_sample() const;  // one forward pass for one row

 private:
  torch::Tensor time_embedding(const torch::Tensor& t) const;
  int64_t x_dim_, cond_dim_, time_dim_;
  bool fourier_;
  MLPOptions mlp_opt_;
  MLP mlp_{nullptr};
  ActionHead head_{nullptr};
  torch::Tensor freqs_;  // buffer: Fourier frequencies (saved with the model)
};
TORCH_MODULE(VectorField);

// Euler integration with `nfe` uniform steps: x_{k+1} = x_k + v(k/nfe, x_k | c) / nfe.
// The action head's prefix (its cross-attention keys/values of c) is computed once per call,
// not once per step.
torch::Tensor euler_sample(VectorField& field, const torch::Tensor& z, const torch::Tensor& c, int64_t nfe,
                           bool clip = false, double clip_value = 1.0);

template <class V>
void FlowConfig::visit(V& v) {
  v("architecture", architecture, one_of({"mlp", "action_head"}));
  v.section("head", head);
  v("hidden", hidden, at_least(1));
  v("activation", activation, one_of({"gelu", "relu", "silu", "tanh"}));
  v("layer_norm", layer_norm);
  v("time_features", time_features, one_of({"raw", "fourier"}));
  v("fourier_dim", fourier_dim, even_at_least(2));
  v("nfe", nfe, at_least(1));
  v("clip", clip);
  v("clip_value", clip_value, positive());
}

}  // namespace otql
