// A fused CPU backward pass for the two gradient steps of every flow + critic update: the
// critic's TD loss (eq. 6) and the CFM loss on the coupling's pairs (eq. 1). LibTorch's
// autograd ran them at ~75 GFLOP/s on one core here (OpenBLAS at the Haswell kernel, per-op
// dispatch, a graph per row block) against ~220 for the packed AVX-512 tiles of
// otql/nn/fast_forward.h; so the forward keeps its activations and the backward runs the same
// tiles: dX = dH·Wᵀ against Wᵀ packed once per update, dW = Xᵀ·dH against the block's own dH
// (or X) packed per call. Same row blocks as otql/nn/row_blocks.h, one per intra-op thread;
// each block's gradient is its own part, summed in block order by the optimizer step, so a
// result depends on the thread count as autograd's does and on nothing else. Matches
// autograd to float rounding (tests/nn/test_fast_backward.cpp); GELU's erf is the fused
// forward's (A&S 7.1.28, |error| ≤ 3e-7).
// Supported: MLP layers with gelu/relu/silu/tanh and LayerNorm without affine parameters
// (the critic's); anything else (affine LayerNorm, the action-head architecture, non-float or
// non-CPU tensors) reports unsupported and the caller keeps autograd.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "otql/nn/fast_forward.h"
#include "otql/nn/row_blocks.h"

namespace otql {

class CriticEnsembleImpl;
class VectorFieldImpl;

// One MLP for training on raw floats: forward keeping activations, backward to the weights.
class FastMLPGrad {
 public:
  // Weight layout of the parameters the gradients are written for: torch::nn::Linear's
  // [out][in], or an EnsembleLinear head's [in][out].
  enum class Layout { out_in, in_out };
  struct Workspace {  // one per row block; reused across calls (no allocation once warm)
    std::vector<float> acts, inv, g, g2, xt;
    FastLayer tmp;
    const float* x0 = nullptr;  // the last forward's input (the caller keeps it alive)
    int64_t rows = 0;
  };

  static FastMLPGrad from_mlp(MLPImpl& mlp, const std::string& activation, FastIsa isa = best_fast_isa());
  static FastMLPGrad from_critic_head(CriticEnsembleImpl& critic, int64_t k, FastIsa isa = best_fast_isa());

  // y = MLP(x) for x [rows, in], keeping what backward needs in w; returns y [rows, out] (in w).
  const float* forward(const float* x, int64_t rows, Workspace& w) const;
  // From dy [rows, out] = dL/dy of the last forward on w: dW[l] (in layout()) and db[l] for each layer.
  void backward(const float* dy, Workspace& w, const std::vector<float*>& dW, const std::vector<float*>& db) const;
  size_t num_layers() const { return fwd_.size(); }
  Layout layout() const { return layout_; }

 private:
  struct LayerParams {  // one layer's parameters in layout_ (the caller keeps them alive)
    const float *w, *b;
    int64_t in, out;
    int activation = 0;
    bool layer_norm = false;
  };
  void pack(const std::vector<LayerParams>& layers);
  std::vector<FastLayer> fwd_;  // packed W [in][out] with bias, activation and LayerNorm flags
  std::vector<FastLayer> bwd_;  // packed Wᵀ [out][in], zero bias: dX = dH·Wᵀ
  Layout layout_ = Layout::out_in;
  FastIsa isa_ = FastIsa::generic;
  std::vector<torch::Tensor> keep_;  // the parameters borrowed layers read in place
};

// True when the critic's gradients can run fused: float parameters on the CPU (every
// activation; LayerNorm has no affine parameters there).
bool fast_critic_grad_supported(CriticEnsembleImpl& critic);
// L_Q = Σ_k Σ_j (Q_k(s_j, a_j) − y_j)² / B and its gradient (critic_step's loss), by row
// blocks: loss, stats = Σ Q / (K·B) (the mean Q), parts in the order of `params`
// (critic.parameters()).
BlockGradients fast_critic_gradients(CriticEnsembleImpl& critic, const std::vector<torch::Tensor>& params,
                                     const torch::Tensor& s, const torch::Tensor& a, const torch::Tensor& y,
                                     FastIsa isa = best_fast_isa());

// True when the CFM gradients of `field` can run fused: an MLP field without affine
// LayerNorm, float on the CPU, and every trainable tensor of `params` one of its Linear layers'.
bool fast_cfm_grad_supported(VectorFieldImpl& field, const std::vector<torch::Tensor>& params);
// L = Σ_j w_j Σ_d m_jd (v(t_j, x_t | c_j) − (a_j − z_j))²_d / B (cfm_loss's mean), with x_t =
// t a + (1 − t) z, and its gradient by row blocks; w, mask optional as in cfm_loss.
BlockGradients fast_cfm_gradients(VectorFieldImpl& field, const std::string& activation,
                                  const std::vector<torch::Tensor>& params, const torch::Tensor& z,
                                  const torch::Tensor& a, const torch::Tensor& c, const torch::Tensor& t,
                                  const torch::Tensor& weights, const torch::Tensor& dim_mask,
                                  FastIsa isa = best_fast_isa());

}  // namespace otql
