// A fused, autograd-free CPU forward of the in-project VLA encoder (otql/nn/vla_backbone.h) for
// the small batches of acting (one robot, one env: batch 1): the patch embedding, the word and
// state embeddings, `layers` post-norm transformer encoder layers (ReLU feed-forward, key
// padding mask on PAD words) and the final LayerNorm, on raw floats with the packed dense
// kernels of otql/nn/fast_forward.h. LibTorch's path costs ~4 ms per call here, nearly all of
// it per-op dispatch on 33 tokens of width 64 (issue 16 §3); this one does the same
// arithmetic in one pass. Results match VLAEncoder's forward to float rounding (tested).
#pragma once

#include <cstdint>
#include <vector>

#include "otql/nn/fast_forward.h"

namespace otql {

class VLAEncoderImpl;

class FastVLAEncoder {
 public:
  // A snapshot of the encoder's weights (frozen: they never change after loading).
  explicit FastVLAEncoder(VLAEncoderImpl& enc, FastIsa isa = best_fast_isa());
  // frames uint8 [B, cameras·S·S·3] (HWC per camera), words int64 [B, max_words], state
  // float [B, state_dim] (normalized, zero-padded) → out float [B, T, d].
  void forward(const uint8_t* frames, const int64_t* words, const float* state, int64_t B, float* out) const;
  int64_t tokens() const { return T_; }
  int64_t dim() const { return d_; }

 private:
  struct Layer {
    FastMLP qkv, out, ff1, ff2;  // in_proj (d → 3d), out_proj, linear1 (ReLU), linear2
    std::vector<float> n1w, n1b, n2w, n2b;
  };
  int64_t S_, C_, p_, d_, heads_, W_, state_dim_, P_, T_;
  FastMLP patch_, state_;
  std::vector<float> word_, image_pos_, camera_, word_pos_, nw_, nb_;  // word_: [vocab][d]
  int64_t vocab_ = 0;
  std::vector<Layer> layers_;
  mutable std::vector<float> x_, a_, b_, qkv_, att_, scores_, patches_, ws_;  // reused buffers (one caller at a time)
  mutable std::vector<uint8_t> masked_;  // the PAD mask of the current row, reused like the buffers above
};

}  // namespace otql
