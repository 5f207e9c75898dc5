// A fused, autograd-free CPU forward for small inference batches (a policy acting in one env:
// best of N = 5 candidates → 5 rows). LibTorch's path pays OpenBLAS's packing of every
// weight matrix on each call and per-op dispatch, ~0.45 ms per Euler step of a 4×512 flow at
// 5 rows (perf: 21 % in sgemm's copy routines); here each layer is one pass over its weight
// rows (stored [in][out]), reused for 4 input rows at a time, with a vectorized erf for GELU.
// Used for inference and evaluation only; training stays on LibTorch autograd. Results match
// the LibTorch forward to float rounding (tested).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace otql {

class MLPImpl;
class VectorFieldImpl;
class CriticEnsembleImpl;

// One dense layer, weights [in][out] row-major (transposed from torch's Linear), then an activation and an optional LayerNorm.
struct FastLayer {
  int64_t in = 0, out = 0;
  std::vector<float> w, b;
  int activation = 0;       // 0 none, 1 gelu, 2 relu, 3 silu, 4 tanh
  bool layer_norm = false;  // over the layer's outputs
  std::vector<float> ln_w, ln_b;  // affine LayerNorm parameters (empty: none)
};

class FastMLP {
 public:
  FastMLP() = default;
  static FastMLP from_mlp(MLPImpl& mlp, const std::string& activation);
  // Head k of a critic ensemble as a plain MLP.
  static FastMLP from_critic_head(CriticEnsembleImpl& critic, int64_t k, const std::string& activation,
                                  bool layer_norm);
  // y [rows, out] = MLP(x [rows, in]); `scratch` is resized as needed (no allocation once warm).
  void forward(const float* x, int64_t rows, float* y, std::vector<float>& scratch) const;
  int64_t in() const { return layers_.front().in; }
  int64_t out() const { return layers_.back().out; }

 private:
  std::vector<FastLayer> layers_;
};

// Best-of-N Euler sampling of a flow ranked by the mean of a critic ensemble, on raw floats:
// the fused counterpart of agents/actor_critic.h's best_of_n for small batches. Noise comes
// from torch's generator as in the LibTorch path, so both give the same samples.
class FastBestOfN {
 public:
  FastBestOfN(VectorFieldImpl& field, const std::string& flow_activation, CriticEnsembleImpl& critic,
              const std::string& critic_activation, bool critic_layer_norm, int64_t nfe, bool clip,
              double clip_value);
  // c: normalized conditions [B, do] on the CPU → chunks [B, D].
  torch::Tensor sample(const torch::Tensor& c, int64_t n);

 private:
  FastMLP field_;
  std::vector<FastMLP> heads_;
  std::vector<float> freqs_;
  int64_t x_dim_, cond_dim_, time_dim_, nfe_;
  bool fourier_, clip_;
  float clip_value_;
  std::vector<float> in_, v_, q_, cin_, scratch_;
};

}  // namespace otql
