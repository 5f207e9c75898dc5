// The packed dense kernels of otql/nn/fast_forward.cpp, for the fused backward pass
// (otql/nn/fast_backward.h): the same register tiles multiply by weights packed once per
// update (the forward and the input gradient) or by a block's own activations packed per
// call (the weight gradient). Internal to otql/nn.
#pragma once

#include <string>
#include <vector>

#include "otql/nn/fast_forward.h"

namespace otql::fast_kernels {

int activation_code(const std::string& name);  // 1 gelu, 2 relu, 3 silu, 4 tanh; throws otherwise
int panel_width(FastIsa isa);                   // outputs per packed panel (0: the generic path)
// Packs L.w [in][out] and L.b into L.packed / L.packed_b for panels of P outputs.
void pack(FastLayer& L, int P);
// y [rows, L.out] = x [rows, L.in] · L.w + L.b, by the kernel of `isa` (packed unless generic).
void dense(FastIsa isa, const FastLayer& L, const float* x, int64_t rows, float* y);
void activate(FastIsa isa, float* v, int64_t n, int code);             // in place, one row
// In place, one row (affine when L has ln_w/ln_b); returns 1/σ.
float layer_norm(FastIsa isa, float* v, int64_t n, const FastLayer& L);
// L becomes the zero-bias layer of the matrix m [in][out] (row-major), packed for `isa`;
// L's buffers are reused (no allocation once warm).
void pack_matrix(const float* m, int64_t in, int64_t out, FastIsa isa, FastLayer& L);
// The same for mᵀ, m [rows][cols] row-major (a layer with in = cols, out = rows), without a
// transposed copy.
void pack_matrix_transposed(const float* m, int64_t rows, int64_t cols, FastIsa isa, FastLayer& L);
// Whether a layer of `out` outputs can read its W [in][out] in place (the tiles then load each
// panel's rows with a stride of out): out a multiple of the panel width, or 1.
bool can_borrow(int64_t out, FastIsa isa);
// L becomes the layer of m [in][out] with bias (null: zero) read in place, nothing copied: m
// must stay alive and unchanged while L is used (the caller's, or L.keep). Same results as
// packing. Requires can_borrow.
void borrow_matrix(const float* m, int64_t in, int64_t out, const float* bias, FastIsa isa, FastLayer& L);
// borrow_matrix (zero bias) where the width allows, else pack_matrix.
void pack_or_borrow(const float* m, int64_t in, int64_t out, FastIsa isa, FastLayer& L);
// One layer to pack from a parameter's own memory: W as [in][out] (in_out) or [out][in]
// (torch::nn::Linear), and the bias (null: zero); `borrow`: read an [in][out] W in place
// where can_borrow allows (the caller keeps the memory alive and unchanged).
struct PackJob {
  const float* m;
  bool in_out;
  int64_t in, out;
  const float* bias;
  FastLayer* L;
  bool borrow = false;
};
// Packs every job's layer for `isa` (activation and LayerNorm fields untouched), the panels
// split over the intra-op threads by size unless called inside a parallel region; the same
// floats as pack_matrix / pack_matrix_transposed whatever the thread count.
void pack_layers(const std::vector<PackJob>& jobs, FastIsa isa);

}  // namespace otql::fast_kernels
