#include "otql/nn/fast_forward.h"
#include "otql/nn/fast_kernels.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <cmath>

#include "otql/nn/critic.h"
#include "otql/core/fast_math.h"
#include "otql/nn/flow.h"
#include "otql/nn/mlp.h"

#if defined(__x86_64__) && defined(__GNUC__)
#include <immintrin.h>
#endif

namespace otql {

#define OTQL_KERNEL inline __attribute__((always_inline))

namespace {

std::vector<float> to_vec(const torch::Tensor& t) {
  auto c = t.detach().to(torch::kCPU, torch::kFloat).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

int activation_code(const std::string& name) {
  if (name == "gelu") return 1;
  if (name == "relu") return 2;
  if (name == "silu") return 3;
  if (name == "tanh") return 4;
  throw std::invalid_argument("fast forward: unknown activation '" + name + "'");
}

// The kernels are compiled three times, for baseline x86-64 (SSE2: the project's flags, where
// they ran at ~18 GFLOP/s), with AVX2 + FMA and with AVX-512F, and picked by a CPU feature
// test at run time (FastIsa).
OTQL_KERNEL void activate_body(float* v, int64_t n, int code) {
  switch (code) {
    case 1:
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) v[i] = 0.5f * v[i] * (1.f + fm::erf(v[i] * 0.70710678f));
      break;
    case 2:
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) v[i] = fm::max(v[i], 0.f);
      break;
    case 3:
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) v[i] = v[i] / (1.f + fm::exp(-v[i]));
      break;
    case 4:
      for (int64_t i = 0; i < n; ++i) v[i] = std::tanh(v[i]);
      break;
    default:
      break;
  }
}

// Returns 1/σ (the fused backward keeps it).
OTQL_KERNEL float layer_norm_body(float* v, int64_t n, const float* w, const float* b) {
  float m = 0, s2 = 0;
#pragma omp simd reduction(+ : m)
  for (int64_t i = 0; i < n; ++i) m += v[i];
  m /= float(n);
#pragma omp simd reduction(+ : s2)
  for (int64_t i = 0; i < n; ++i) s2 += (v[i] - m) * (v[i] - m);
  const float inv = 1.f / std::sqrt(s2 / float(n) + 1e-5f);
  if (w) {
#pragma omp simd
    for (int64_t i = 0; i < n; ++i) v[i] = (v[i] - m) * inv * w[i] + b[i];
  } else {
#pragma omp simd
    for (int64_t i = 0; i < n; ++i) v[i] = (v[i] - m) * inv;
  }
  return inv;
}

// Generic path: y[r][:] = b + Σ_i x[r][i]·Wt[i][:] (W stored transposed, [in][out]), a tile of
// 4 rows × 16 outputs kept in registers while i runs over the inputs.
OTQL_KERNEL void dense_body(const FastLayer& L, const float* x, int64_t rows, float* y) {
  const int64_t in = L.in, out = L.out;
  const float* b = L.b.data();
  constexpr int64_t kJ = 16, kR = 4;
  for (int64_t r = 0; r < rows; r += kR) {
    const int64_t nr = std::min<int64_t>(kR, rows - r);
    const float* xr[kR];
    for (int64_t q = 0; q < kR; ++q) xr[q] = x + (r + std::min(q, nr - 1)) * in;  // pad by repeating a row
    int64_t j0 = 0;
    for (; j0 + kJ <= out; j0 += kJ) {
      float acc[kR][kJ];
      for (int64_t q = 0; q < kR; ++q)
        for (int64_t j = 0; j < kJ; ++j) acc[q][j] = b[j0 + j];
      for (int64_t i = 0; i < in; ++i) {
        const float* w = L.w.data() + i * out + j0;
        const float a0 = xr[0][i], a1 = xr[1][i], a2 = xr[2][i], a3 = xr[3][i];
#pragma omp simd
        for (int64_t j = 0; j < kJ; ++j) {
          acc[0][j] += a0 * w[j];
          acc[1][j] += a1 * w[j];
          acc[2][j] += a2 * w[j];
          acc[3][j] += a3 * w[j];
        }
      }
      for (int64_t q = 0; q < nr; ++q) std::copy(acc[q], acc[q] + kJ, y + (r + q) * out + j0);
    }
    for (; j0 < out; ++j0)  // remainder outputs
      for (int64_t q = 0; q < nr; ++q) {
        float a = b[j0];
        for (int64_t i = 0; i < in; ++i) a += xr[q][i] * L.w[size_t(i * out + j0)];
        y[(r + q) * out + j0] = a;
      }
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
// Packed paths: the weights of each panel of P outputs are stored [in][P] contiguously
// (zero-padded), so a panel streams through memory once per row tile, and a tile covers all
// rows of a small batch (up to 8 with AVX-512, 6 with AVX2): at 5 candidates every weight
// is loaded once per layer, where the 4-row tile above loaded it twice and computed 8 rows.
// R accumulator pairs + 2 weight registers + 1 broadcast fit the register file.
template <int R>
__attribute__((target("avx512f"))) inline void tile_avx512(const float* x, int64_t ldx, int64_t in, const float* wp,
                                                           int64_t ldw, const float* bp, float* y, int64_t ldy,
                                                           int64_t ncols) {
  __m512 a0[R], a1[R];
  const __m512 b0 = _mm512_loadu_ps(bp), b1 = _mm512_loadu_ps(bp + 16);
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) a0[r] = b0, a1[r] = b1;
  for (int64_t i = 0; i < in; ++i) {
    const __m512 w0 = _mm512_loadu_ps(wp + ldw * i), w1 = _mm512_loadu_ps(wp + ldw * i + 16);
#pragma GCC unroll 8
    for (int r = 0; r < R; ++r) {
      const __m512 xv = _mm512_set1_ps(x[r * ldx + i]);
      a0[r] = _mm512_fmadd_ps(xv, w0, a0[r]);
      a1[r] = _mm512_fmadd_ps(xv, w1, a1[r]);
    }
  }
  const __mmask16 m0 = ncols >= 16 ? __mmask16(0xFFFF) : __mmask16((1u << ncols) - 1);
  const __mmask16 m1 = ncols >= 32 ? __mmask16(0xFFFF) : ncols > 16 ? __mmask16((1u << (ncols - 16)) - 1) : __mmask16(0);
#pragma GCC unroll 8
  for (int r = 0; r < R; ++r) {
    _mm512_mask_storeu_ps(y + r * ldy, m0, a0[r]);
    _mm512_mask_storeu_ps(y + r * ldy + 16, m1, a1[r]);
  }
}

template <int R>
__attribute__((target("avx2,fma"))) inline void tile_avx2(const float* x, int64_t ldx, int64_t in, const float* wp,
                                                          int64_t ldw, const float* bp, float* y, int64_t ldy,
                                                          int64_t ncols) {
  __m256 a0[R], a1[R];
  const __m256 b0 = _mm256_loadu_ps(bp), b1 = _mm256_loadu_ps(bp + 8);
#pragma GCC unroll 6
  for (int r = 0; r < R; ++r) a0[r] = b0, a1[r] = b1;
  for (int64_t i = 0; i < in; ++i) {
    const __m256 w0 = _mm256_loadu_ps(wp + ldw * i), w1 = _mm256_loadu_ps(wp + ldw * i + 8);
#pragma GCC unroll 6
    for (int r = 0; r < R; ++r) {
      const __m256 xv = _mm256_broadcast_ss(x + r * ldx + i);
      a0[r] = _mm256_fmadd_ps(xv, w0, a0[r]);
      a1[r] = _mm256_fmadd_ps(xv, w1, a1[r]);
    }
  }
  // Every loop over r is unrolled: an accumulator indexed by a loop variable would make GCC
  // keep the arrays in memory (measured 4x slower).
  if (ncols == 16) {
#pragma GCC unroll 6
    for (int r = 0; r < R; ++r) {
      _mm256_storeu_ps(y + r * ldy, a0[r]);
      _mm256_storeu_ps(y + r * ldy + 8, a1[r]);
    }
  } else {  // the last, partial panel
    const __m256i lane = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
    const __m256i m0 = _mm256_cmpgt_epi32(_mm256_set1_epi32(int(ncols)), lane);
    const __m256i m1 = _mm256_cmpgt_epi32(_mm256_set1_epi32(int(ncols) - 8), lane);
#pragma GCC unroll 6
    for (int r = 0; r < R; ++r) {
      _mm256_maskstore_ps(y + r * ldy, m0, a0[r]);
      _mm256_maskstore_ps(y + r * ldy + 8, m1, a1[r]);
    }
  }
}

template <int P, int MaxR, class Tile>
inline void dense_packed(const FastLayer& L, const float* x, int64_t rows, float* y, const Tile& tile) {
  static const float kZeroBias[32] = {};
  const int64_t panels = (L.out + P - 1) / P;
  for (int64_t r0 = 0; r0 < rows; r0 += MaxR) {
    const int nr = int(std::min<int64_t>(MaxR, rows - r0));
    for (int64_t p = 0; p < panels; ++p) {
      // A packed panel is [in][P]; a borrowed matrix is read in place, [in][out] (out a multiple of P).
      const float* wp = L.bw ? L.bw + p * P : L.packed.data() + p * L.in * P;
      const float* bp = L.bw ? (L.bb ? L.bb + p * P : kZeroBias) : L.packed_b.data() + p * P;
      tile(nr, x + r0 * L.in, L.in, L.in, wp, L.bw ? L.out : int64_t(P), bp, y + r0 * L.out + p * P, L.out,
           std::min<int64_t>(P, L.out - p * P));
    }
  }
}

__attribute__((target("avx512f"))) void dense_avx512(const FastLayer& L, const float* x, int64_t rows, float* y) {
  dense_packed<32, 8>(L, x, rows, y, [](int nr, auto... a) {
    switch (nr) {
      case 1: return tile_avx512<1>(a...);
      case 2: return tile_avx512<2>(a...);
      case 3: return tile_avx512<3>(a...);
      case 4: return tile_avx512<4>(a...);
      case 5: return tile_avx512<5>(a...);
      case 6: return tile_avx512<6>(a...);
      case 7: return tile_avx512<7>(a...);
      default: return tile_avx512<8>(a...);
    }
  });
}
__attribute__((target("avx2,fma"))) void dense_avx2(const FastLayer& L, const float* x, int64_t rows, float* y) {
  dense_packed<16, 6>(L, x, rows, y, [](int nr, auto... a) {
    switch (nr) {
      case 1: return tile_avx2<1>(a...);
      case 2: return tile_avx2<2>(a...);
      case 3: return tile_avx2<3>(a...);
      case 4: return tile_avx2<4>(a...);
      case 5: return tile_avx2<5>(a...);
      default: return tile_avx2<6>(a...);
    }
  });
}
// A layer with one output (a critic's Q head) as one dot product per row: in a panel of 32 it
// computed 31 padded columns (8192 multiply-adds per row for 256 useful, ~4 % of a critic's
// forward). Reads L.w [in][1].
OTQL_KERNEL void dense_col_body(const FastLayer& L, const float* x, int64_t rows, float* y) {
  const int64_t in = L.in;
  const float* w = L.bw ? L.bw : L.w.data();
  const float b = L.bw ? (L.bb ? L.bb[0] : 0.f) : L.packed.empty() ? L.b[0] : L.packed_b[0];
  for (int64_t r = 0; r < rows; ++r) {
    const float* xr = x + r * in;
    float acc = 0.f;
#pragma omp simd reduction(+ : acc)
    for (int64_t i = 0; i < in; ++i) acc += xr[i] * w[i];
    y[r] = acc + b;
  }
}
__attribute__((target("avx512f"))) void dense_col_avx512(const FastLayer& L, const float* x, int64_t rows, float* y) {
  dense_col_body(L, x, rows, y);
}
__attribute__((target("avx2,fma"))) void dense_col_avx2(const FastLayer& L, const float* x, int64_t rows, float* y) {
  dense_col_body(L, x, rows, y);
}
__attribute__((target("avx512f"))) void activate_avx512(float* v, int64_t n, int code) { activate_body(v, n, code); }
__attribute__((target("avx2,fma"))) void activate_avx2(float* v, int64_t n, int code) { activate_body(v, n, code); }
__attribute__((target("avx512f"))) float layer_norm_avx512(float* v, int64_t n, const float* w, const float* b) {
  return layer_norm_body(v, n, w, b);
}
__attribute__((target("avx2,fma"))) float layer_norm_avx2(float* v, int64_t n, const float* w, const float* b) {
  return layer_norm_body(v, n, w, b);
}
bool cpu_has(FastIsa isa) {
  if (isa == FastIsa::avx512) return __builtin_cpu_supports("avx512f");
  if (isa == FastIsa::avx2) return __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
  return true;
}
#else
void dense_avx512(const FastLayer& L, const float* x, int64_t rows, float* y) { dense_body(L, x, rows, y); }
void dense_avx2(const FastLayer& L, const float* x, int64_t rows, float* y) { dense_body(L, x, rows, y); }
void dense_col_avx512(const FastLayer& L, const float* x, int64_t rows, float* y) { dense_body(L, x, rows, y); }
void dense_col_avx2(const FastLayer& L, const float* x, int64_t rows, float* y) { dense_body(L, x, rows, y); }
void activate_avx512(float* v, int64_t n, int code) { activate_body(v, n, code); }
void activate_avx2(float* v, int64_t n, int code) { activate_body(v, n, code); }
float layer_norm_avx512(float* v, int64_t n, const float* w, const float* b) { return layer_norm_body(v, n, w, b); }
float layer_norm_avx2(float* v, int64_t n, const float* w, const float* b) { return layer_norm_body(v, n, w, b); }
bool cpu_has(FastIsa isa) { return isa == FastIsa::generic; }
#endif

int panel_width(FastIsa isa) { return isa == FastIsa::avx512 ? 32 : isa == FastIsa::avx2 ? 16 : 0; }

void dense(FastIsa isa, const FastLayer& L, const float* x, int64_t rows, float* y) {
  const bool col = L.out == 1 && (L.bw || int64_t(L.w.size()) == L.in);
  if (col && isa == FastIsa::avx512) dense_col_avx512(L, x, rows, y);
  else if (col && isa == FastIsa::avx2) dense_col_avx2(L, x, rows, y);
  else if (isa == FastIsa::avx512) dense_avx512(L, x, rows, y);
  else if (isa == FastIsa::avx2) dense_avx2(L, x, rows, y);
  else dense_body(L, x, rows, y);
}
void activate(FastIsa isa, float* v, int64_t n, int code) {
  if (isa == FastIsa::avx512) activate_avx512(v, n, code);
  else if (isa == FastIsa::avx2) activate_avx2(v, n, code);
  else activate_body(v, n, code);
}
float layer_norm(FastIsa isa, float* v, int64_t n, const FastLayer& L) {
  const float* w = L.ln_w.empty() ? nullptr : L.ln_w.data();
  const float* b = L.ln_b.empty() ? nullptr : L.ln_b.data();
  if (isa == FastIsa::avx512) return layer_norm_avx512(v, n, w, b);
  if (isa == FastIsa::avx2) return layer_norm_avx2(v, n, w, b);
  return layer_norm_body(v, n, w, b);
}

}  // namespace

namespace fast_kernels {
int activation_code(const std::string& name) { return otql::activation_code(name); }
int panel_width(FastIsa isa) { return otql::panel_width(isa); }
void dense(FastIsa isa, const FastLayer& L, const float* x, int64_t rows, float* y) { otql::dense(isa, L, x, rows, y); }
void activate(FastIsa isa, float* v, int64_t n, int code) { otql::activate(isa, v, n, code); }
float layer_norm(FastIsa isa, float* v, int64_t n, const FastLayer& L) { return otql::layer_norm(isa, v, n, L); }
#if defined(__x86_64__) && defined(__GNUC__)
// d[k][j] = s[j][k] for an 8 × 8 block (row strides lds, ldd).
__attribute__((target("avx2"))) void transpose8x8(const float* s, int64_t lds, float* d, int64_t ldd) {
  __m256 r[8], t[8];
  for (int k = 0; k < 8; ++k) r[k] = _mm256_loadu_ps(s + k * lds);
  for (int k = 0; k < 8; k += 2) t[k] = _mm256_unpacklo_ps(r[k], r[k + 1]), t[k + 1] = _mm256_unpackhi_ps(r[k], r[k + 1]);
  r[0] = _mm256_shuffle_ps(t[0], t[2], 0x44), r[1] = _mm256_shuffle_ps(t[0], t[2], 0xEE);
  r[2] = _mm256_shuffle_ps(t[1], t[3], 0x44), r[3] = _mm256_shuffle_ps(t[1], t[3], 0xEE);
  r[4] = _mm256_shuffle_ps(t[4], t[6], 0x44), r[5] = _mm256_shuffle_ps(t[4], t[6], 0xEE);
  r[6] = _mm256_shuffle_ps(t[5], t[7], 0x44), r[7] = _mm256_shuffle_ps(t[5], t[7], 0xEE);
  for (int k = 0; k < 4; ++k) {
    _mm256_storeu_ps(d + k * ldd, _mm256_permute2f128_ps(r[k], r[k + 4], 0x20));
    _mm256_storeu_ps(d + (k + 4) * ldd, _mm256_permute2f128_ps(r[k], r[k + 4], 0x31));
  }
}
bool transpose_fast() {
  static const bool avx2 = __builtin_cpu_supports("avx2");
  return avx2;
}
#else
void transpose8x8(const float* s, int64_t lds, float* d, int64_t ldd) {
  for (int j = 0; j < 8; ++j)
    for (int k = 0; k < 8; ++k) d[k * ldd + j] = s[j * lds + k];
}
bool transpose_fast() { return false; }
#endif

namespace {
// Sizes L as the layer in → out packed for `isa` (buffers reused when already that size), the
// one-column kernel's w from m, zero bias; the panels are left to fill_panel.
void size_layer(const float* m, int64_t in, int64_t out, FastIsa isa, FastLayer& L) {
  L.in = in, L.out = out, L.bw = L.bb = nullptr, L.keep_w = L.keep_b = torch::Tensor();
  const int P = otql::panel_width(isa);
  const int64_t panels = (out + P - 1) / P;
  L.packed.resize(size_t(panels * in * P)), L.packed_b.assign(size_t(panels * P), 0.f);
  if (out == 1) L.w.assign(m, m + in);  // the one-column kernel reads w ([in][1] = [1][in])
  else L.w.clear();
}
// Panel p of L (P outputs, [in][P], zero-padded) from m: [in][out] when in_out, else [out][in].
void fill_panel(const float* m, bool in_out, int64_t p, int P, FastLayer& L) {
  const int64_t in = L.in, out = L.out, width = std::min<int64_t>(P, out - p * P);
  float* dst = L.packed.data() + p * in * P;
  if (in_out) {  // rows of m outer, the panel's columns inner: both sides contiguous
    for (int64_t i = 0; i < in; ++i, dst += P) {
      std::copy(m + i * out + p * P, m + i * out + p * P + width, dst);
      std::fill(dst + width, dst + P, 0.f);
    }
    return;
  }
  // Output j of the panel is row p·P + j of m: 8 × 8 blocks transposed in registers (a
  // float at a time this was 0.4 ms of every training step: a Linear's forward and a critic's
  // dX are packed at each update), the edges a float at a time.
  const float* src = m + p * P * in;
  const int64_t j8 = transpose_fast() ? width / 8 * 8 : 0, c8 = in / 8 * 8;
  for (int64_t j = 0; j < j8; j += 8)
    for (int64_t c = 0; c < c8; c += 8) transpose8x8(src + j * in + c, in, dst + c * P + j, P);
  for (int64_t j = 0; j < width; ++j)
    for (int64_t c = j < j8 ? c8 : 0; c < in; ++c) dst[c * P + j] = src[j * in + c];
  for (int64_t j = width; j < P; ++j)
    for (int64_t c = 0; c < in; ++c) dst[c * P + j] = 0.f;
}
// The generic kernel's layout: w [in][out], b (zero).
void fill_generic(const float* m, bool in_out, int64_t in, int64_t out, FastLayer& L) {
  L.in = in, L.out = out, L.packed.clear(), L.packed_b.clear(), L.bw = L.bb = nullptr, L.keep_w = L.keep_b = torch::Tensor();
  L.b.assign(size_t(out), 0.f);
  if (in_out) {
    L.w.assign(m, m + in * out);
    return;
  }
  L.w.resize(size_t(in * out));
  for (int64_t o = 0; o < out; ++o)
    for (int64_t i = 0; i < in; ++i) L.w[size_t(i * out + o)] = m[o * in + i];
}
void pack_one(const float* m, bool in_out, int64_t in, int64_t out, FastIsa isa, FastLayer& L) {
  const int P = otql::panel_width(isa);
  if (P == 0) return fill_generic(m, in_out, in, out, L);
  size_layer(m, in, out, isa, L);
  for (int64_t p = 0; p < (out + P - 1) / P; ++p) fill_panel(m, in_out, p, P, L);
}
}  // namespace

// Packs L.w [in][out] (and L.b) into panels of P outputs, [panel][in][P], zero-padded: the
// from_layers path, which keeps w and b so that set_isa can repack.
void pack(FastLayer& L, int P) {
  L.packed.clear(), L.packed_b.clear();
  if (P == 0) return;
  const int64_t panels = (L.out + P - 1) / P;
  L.packed.resize(size_t(panels * L.in * P));  // every value written by fill_panel (pads zeroed there)
  L.packed_b.assign(size_t(panels * P), 0.f);
  std::copy(L.b.begin(), L.b.begin() + L.out, L.packed_b.begin());  // output o at o: panels are consecutive
  for (int64_t p = 0; p < panels; ++p) fill_panel(L.w.data(), /*in_out=*/true, p, P, L);
}
void pack_matrix(const float* m, int64_t in, int64_t out, FastIsa isa, FastLayer& L) {
  pack_one(m, /*in_out=*/true, in, out, isa, L);
}
void pack_matrix_transposed(const float* m, int64_t rows, int64_t cols, FastIsa isa, FastLayer& L) {
  pack_one(m, /*in_out=*/false, cols, rows, isa, L);  // the layer of mᵀ [cols][rows]
}

bool can_borrow(int64_t out, FastIsa isa) {
  const int P = otql::panel_width(isa);
  return P > 0 && (out == 1 || out % P == 0);
}
void borrow_matrix(const float* m, int64_t in, int64_t out, const float* bias, FastIsa isa, FastLayer& L) {
  TORCH_CHECK(can_borrow(out, isa), "fast forward: a ", out, "-wide layer cannot be read in place");
  L.in = in, L.out = out, L.bw = m, L.bb = bias;
  L.packed.clear(), L.packed_b.clear(), L.w.clear(), L.b.clear();  // capacity kept (workspaces)
}
void pack_or_borrow(const float* m, int64_t in, int64_t out, FastIsa isa, FastLayer& L) {
  if (can_borrow(out, isa)) borrow_matrix(m, in, out, nullptr, isa, L);
  else pack_matrix(m, in, out, isa, L);
}

void pack_layers(const std::vector<PackJob>& jobs, FastIsa isa) {
  const int P = otql::panel_width(isa);
  struct Panel {
    const PackJob* job;
    int64_t p;
  };
  std::vector<Panel> panels;
  std::vector<int64_t> end_cost;  // cumulative floats packed up to and including each panel
  int64_t total = 0;
  for (const auto& j : jobs) {
    if (j.borrow && j.in_out && can_borrow(j.out, isa)) {
      borrow_matrix(j.m, j.in, j.out, j.bias, isa, *j.L);
      continue;
    }
    if (P == 0) {
      fill_generic(j.m, j.in_out, j.in, j.out, *j.L);
      if (j.bias) std::copy(j.bias, j.bias + j.out, j.L->b.begin());
      continue;
    }
    size_layer(j.m, j.in, j.out, isa, *j.L);
    if (j.bias) std::copy(j.bias, j.bias + j.out, j.L->packed_b.begin());  // output o at o: panels are consecutive
    for (int64_t p = 0; p < (j.out + P - 1) / P; ++p) {
      panels.push_back({&j, p});
      end_cost.push_back(total += j.in * P);
    }
  }
  if (panels.empty()) return;
  const auto fill = [&](size_t lo, size_t hi) {
    for (size_t i = lo; i < hi; ++i) fill_panel(panels[i].job->m, panels[i].job->in_out, panels[i].p, P, *panels[i].job->L);
  };
  // Packing runs at every update (the weights change), once per network: serial it was 7 % of
  // a 2-thread OTQL step. Each thread takes an equal share of the floats (panels are
  // independent), below ~128 KB of weights one thread does it all.
  const int64_t threads = at::in_parallel_region() ? 1 : std::min<int64_t>(at::get_num_threads(), total / 32768);
  if (threads < 2) return fill(0, panels.size());
  at::parallel_for(0, threads, 1, [&](int64_t t0, int64_t t1) {
    for (int64_t t = t0; t < t1; ++t) {
      // Panels whose cumulative cost ends in (total·t/T, total·(t+1)/T].
      const auto first = [&](int64_t k) {
        return size_t(std::upper_bound(end_cost.begin(), end_cost.end(), total * k / threads) - end_cost.begin());
      };
      fill(first(t), first(t + 1));
    }
  });
}
}  // namespace fast_kernels

FastIsa best_fast_isa() {
  static const FastIsa best =
      cpu_has(FastIsa::avx512) ? FastIsa::avx512 : cpu_has(FastIsa::avx2) ? FastIsa::avx2 : FastIsa::generic;
  return best;
}

bool fast_isa_supported(FastIsa isa) { return cpu_has(isa); }

const char* fast_isa_name(FastIsa isa) {
  return isa == FastIsa::avx512 ? "avx512" : isa == FastIsa::avx2 ? "avx2" : "generic";
}

void FastMLP::set_isa(FastIsa isa) {
  if (!fast_isa_supported(isa)) throw std::invalid_argument(std::string("fast forward: this CPU lacks ") + fast_isa_name(isa));
  isa_ = isa;
  for (auto& L : layers_) fast_kernels::pack(L, panel_width(isa));
}

FastMLP FastMLP::from_layers(std::vector<FastLayer> layers, FastIsa isa) {
  FastMLP f;
  f.layers_ = std::move(layers);
  f.set_isa(isa);
  return f;
}

FastMLP FastMLP::from_mlp(MLPImpl& mlp, const std::string& activation, FastIsa isa) {
  if (!fast_isa_supported(isa)) throw std::invalid_argument(std::string("fast forward: this CPU lacks ") + fast_isa_name(isa));
  FastMLP f;
  f.isa_ = isa;
  const int act = activation_code(activation);
  std::vector<torch::Tensor> keep;  // the parameters' float memory, alive until packed
  std::vector<fast_kernels::PackJob> jobs;
  for (const auto& child : mlp.children().front()->children()) {  // the Sequential's modules
    if (auto* lin = child->as<torch::nn::Linear>()) {
      auto w = lin->weight.detach().to(torch::kCPU, torch::kFloat).contiguous();
      auto b = lin->bias.detach().to(torch::kCPU, torch::kFloat).contiguous();
      f.layers_.emplace_back();
      jobs.push_back({w.data_ptr<float>(), /*in_out=*/false, w.size(1), w.size(0), b.data_ptr<float>(), nullptr});
      keep.push_back(w), keep.push_back(b);
    } else if (auto* ln = child->as<torch::nn::LayerNorm>()) {
      f.layers_.back().layer_norm = true;
      if (ln->options.elementwise_affine()) f.layers_.back().ln_w = to_vec(ln->weight), f.layers_.back().ln_b = to_vec(ln->bias);
    } else {
      f.layers_.back().activation = act;  // the activation module after a hidden Linear
    }
  }
  for (size_t l = 0; l < jobs.size(); ++l) jobs[l].L = &f.layers_[l];  // layers_ no longer grows
  fast_kernels::pack_layers(jobs, isa);
  return f;
}

FastMLP FastMLP::from_critic_head(CriticEnsembleImpl& critic, int64_t k, const std::string& activation,
                                  bool layer_norm, FastIsa isa, FastWeights weights) {
  if (!fast_isa_supported(isa)) throw std::invalid_argument(std::string("fast forward: this CPU lacks ") + fast_isa_name(isa));
  FastMLP f;
  f.isa_ = isa;
  const int act = activation_code(activation);
  const auto children = critic.children();
  std::vector<torch::Tensor> keep;
  std::vector<fast_kernels::PackJob> jobs;
  f.layers_.resize(children.size());
  for (size_t l = 0; l < children.size(); ++l) {
    auto* el = children[l]->as<EnsembleLinearImpl>();
    auto w = el->weight.detach().to(torch::kCPU, torch::kFloat).contiguous();  // [K][in][out]
    auto b = el->bias.detach().to(torch::kCPU, torch::kFloat).contiguous();    // [K][1][out]
    const int64_t in = w.size(1), out = w.size(2);
    jobs.push_back({w.data_ptr<float>() + k * in * out, /*in_out=*/true, in, out, b.data_ptr<float>() + k * out,
                    &f.layers_[l], weights == FastWeights::borrow});
    keep.push_back(w), keep.push_back(b);
    if (l + 1 < children.size()) f.layers_[l].activation = act, f.layers_[l].layer_norm = layer_norm;
  }
  fast_kernels::pack_layers(jobs, isa);
  for (size_t l = 0; l < jobs.size(); ++l)  // a borrowed layer keeps its tensors alive
    if (f.layers_[l].bw) f.layers_[l].keep_w = keep[2 * l], f.layers_[l].keep_b = keep[2 * l + 1];
  return f;
}

void FastMLP::forward(const float* x, int64_t rows, float* y, std::vector<float>& scratch) const {
  int64_t widest = 0;
  for (const auto& L : layers_) widest = std::max(widest, L.out);
  // All layers on 256 rows at a time: the two activation buffers (2 × 256 KB at 256 wide) and a
  // layer's weights stay in a 1 MB L2 (1280 candidate rows at once spilled to L3; measured
  // ≤ 1.5 % faster, within the machine's noise, and it bounds the scratch).
  constexpr int64_t kChunk = 256;
  const int64_t chunk = std::min(rows, kChunk);
  scratch.resize(size_t(2 * chunk * widest));
  for (int64_t r0 = 0; r0 < rows; r0 += chunk) {
    const int64_t n = std::min(chunk, rows - r0);
    float *a = scratch.data(), *b = a + chunk * widest;
    const float* cur = x + r0 * layers_.front().in;
    for (size_t l = 0; l < layers_.size(); ++l) {
      const auto& L = layers_[l];
      float* dst = l + 1 == layers_.size() ? y + r0 * L.out : (cur == a ? b : a);
      dense(isa_, L, cur, n, dst);
      // Row by row: a vector loop's scalar remainder can round differently from its lanes, so
      // over the whole block a row's values would depend on where the block starts (1 vs 2
      // threads gave results 3e-7 apart with GELU on 33-wide layers).
      if (L.activation)
        for (int64_t r = 0; r < n; ++r) activate(isa_, dst + r * L.out, L.out, L.activation);
      if (L.layer_norm)
        for (int64_t r = 0; r < n; ++r) layer_norm(isa_, dst + r * L.out, L.out, L);
      cur = dst;
    }
  }
}

FastCritic::FastCritic(CriticEnsembleImpl& critic, FastIsa isa, FastWeights weights) {
  for (int64_t k = 0; k < critic.num_critics(); ++k)
    heads_.push_back(FastMLP::from_critic_head(critic, k, critic.activation(), critic.layer_norm(), isa, weights));
}

torch::Tensor FastCritic::forward(const torch::Tensor& s_in, const torch::Tensor& a_in) {
  TORCH_CHECK(s_in.dim() == 2 && a_in.dim() == 2 && s_in.size(0) == a_in.size(0),
              "fast critic: s and a must be [R, ds] and [R, da]");
  auto s = s_in.to(torch::kCPU, torch::kFloat).contiguous();
  auto a = a_in.to(torch::kCPU, torch::kFloat).contiguous();
  const int64_t R = s.size(0), ds = s.size(1), da = a.size(1), din = ds + da, K = int64_t(heads_.size());
  TORCH_CHECK(K > 0 && heads_.front().in() == din, "fast critic: input width ", din, " does not match the critic's ",
              K > 0 ? heads_.front().in() : 0);
  auto out = torch::empty({K, R});
  const float *sp = s.data_ptr<float>(), *ap = a.data_ptr<float>();
  float* op = out.data_ptr<float>();
  const auto run = [&](int64_t lo, int64_t hi, Workspace& w) {
    const int64_t rows = hi - lo;
    w.cin.resize(size_t(rows * din)), w.q.resize(size_t(rows));
    for (int64_t r = 0; r < rows; ++r) {  // [s, a], as CriticEnsemble::forward concatenates
      std::copy(sp + (lo + r) * ds, sp + (lo + r + 1) * ds, w.cin.data() + r * din);
      std::copy(ap + (lo + r) * da, ap + (lo + r + 1) * da, w.cin.data() + r * din + ds);
    }
    for (int64_t k = 0; k < K; ++k) {
      heads_[size_t(k)].forward(w.cin.data(), rows, w.q.data(), w.scratch);
      std::copy(w.q.begin(), w.q.end(), op + k * R + lo);
    }
  };
  const int64_t blocks = at::in_parallel_region() ? 1 : std::max<int64_t>(1, std::min<int64_t>(at::get_num_threads(), R / 16));
  auto& work = pool();  // the caller's: the blocks below run on other threads
  if (int64_t(work.size()) < blocks) work.resize(size_t(blocks));
  if (blocks < 2) {
    run(0, R, work[0]);
    return out;
  }
  const int64_t per = (R + blocks - 1) / blocks;
  at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      const int64_t lo = b * per, hi = std::min(R, lo + per);
      if (lo < hi) run(lo, hi, work[size_t(b)]);
    }
  });
  return out;
}

FastBestOfN::FastBestOfN(VectorFieldImpl& field, const std::string& flow_activation, CriticEnsembleImpl& critic,
                         const std::string& critic_activation, bool critic_layer_norm, int64_t nfe, bool clip,
                         double clip_value, FastIsa isa, FastWeights critic_weights)
    : FastBestOfN(field, flow_activation, nfe, clip, clip_value, isa) {
  for (int64_t k = 0; k < critic.num_critics(); ++k)
    heads_.push_back(FastMLP::from_critic_head(critic, k, critic_activation, critic_layer_norm, isa, critic_weights));
}

FastBestOfN::FastBestOfN(VectorFieldImpl& field, const std::string& flow_activation, int64_t nfe, bool clip,
                         double clip_value, FastIsa isa)
    : x_dim_(field.x_dim()), cond_dim_(field.cond_dim()), nfe_(nfe), clip_(clip), clip_value_(float(clip_value)) {
  if (!field.is_mlp()) throw std::invalid_argument("fast forward: only MLP vector fields (flow.architecture: mlp)");
  for (const auto& item : field.named_buffers(false))
    if (item.key() == "freqs") freqs_ = to_vec(item.value());
  fourier_ = field.mlp_options().in != x_dim_ + 1 + cond_dim_;
  time_dim_ = fourier_ ? int64_t(2 * freqs_.size()) : 1;
  for (const auto& child : field.named_children())
    if (child.key() == "mlp") field_ = FastMLP::from_mlp(*child.value()->as<MLPImpl>(), flow_activation, isa);
}

torch::Tensor FastBestOfN::sample(const torch::Tensor& c, int64_t n) {
  // The same draw as the LibTorch path's policy->noise.
  return sample_from(c, torch::randn({c.size(0) * n, x_dim_}), n);
}

torch::Tensor FastBestOfN::sample_from(const torch::Tensor& c, const torch::Tensor& z_in, int64_t n) {
  const int64_t B = c.size(0), R = B * n, D = x_dim_;
  TORCH_CHECK(n == 1 || !heads_.empty(), "fast forward: best of n > 1 needs a critic");
  TORCH_CHECK(z_in.size(0) == R && z_in.size(1) == D, "fast forward: noise must be [B·n, D]");
  auto z = z_in.to(torch::kCPU, torch::kFloat).contiguous();
  auto cc = c.to(torch::kFloat).contiguous();
  auto out = torch::empty({B, D});
  const float *cp = cc.data_ptr<float>(), *zp = z.data_ptr<float>();
  float* op = out.data_ptr<float>();
  // Blocks of states on the intra-op threads, as otql/row_blocks.h does for LibTorch's path.
  // A row's result does not depend on its block (every row is computed the same way in any
  // register tile), so any thread count gives the same chunks.
  const int64_t blocks = at::in_parallel_region() ? 1 : std::min<int64_t>(at::get_num_threads(), R / 16);
  if (blocks < 2) {
    auto& work = pool();
    if (work.empty()) work.resize(1);
    run(cp, zp, B, n, op, work[0]);
    return out;
  }
  auto& work = pool();  // the caller's: the blocks below run on other threads
  if (int64_t(work.size()) < blocks) work.resize(size_t(blocks));
  const int64_t per = (B + blocks - 1) / blocks;
  at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      const int64_t lo = b * per, hi = std::min(B, lo + per);
      if (lo < hi) run(cp + lo * cond_dim_, zp + lo * n * D, hi - lo, n, op + lo * D, work[size_t(b)]);
    }
  });
  return out;
}

void FastBestOfN::run(const float* cp, const float* zp, int64_t B, int64_t n, float* op, Workspace& w) const {
  const int64_t R = B * n, D = x_dim_, dc = cond_dim_, din = D + time_dim_ + dc;
  w.x.assign(zp, zp + R * D);
  auto& x = w.x;
  w.in.resize(size_t(R * din)), w.v.resize(size_t(R * D));
  const float dt = 1.f / float(nfe_);
  float time_row[64];  // this step's time features, the same for every row
  std::vector<float> time_big;
  float* tf = time_dim_ <= 64 ? time_row : (time_big.resize(size_t(time_dim_)), time_big.data());
  for (int64_t k = 0; k < nfe_; ++k) {
    const float t = float(k) * dt;
    if (fourier_) {  // once per step (per row they were ~2 % of a training step's sampling)
      const int64_t h = int64_t(freqs_.size());
      for (int64_t f = 0; f < h; ++f) tf[f] = std::sin(t * freqs_[size_t(f)]);
      for (int64_t f = 0; f < h; ++f) tf[h + f] = std::cos(t * freqs_[size_t(f)]);
    } else {
      tf[0] = t;
    }
    for (int64_t r = 0; r < R; ++r) {  // the field's input [x, time features, condition]
      float* row = w.in.data() + r * din;
      std::copy(x.begin() + r * D, x.begin() + (r + 1) * D, row);
      std::copy(tf, tf + time_dim_, row + D);
      std::copy(cp + (r / n) * dc, cp + (r / n + 1) * dc, row + D + time_dim_);
    }
    field_.forward(w.in.data(), R, w.v.data(), w.scratch);
    for (int64_t i = 0; i < R * D; ++i) x[size_t(i)] += dt * w.v[size_t(i)];
  }
  if (clip_)
    for (auto& v : x) v = std::clamp(v, -clip_value_, clip_value_);
  if (n == 1) {
    std::copy(x.begin(), x.end(), op);
    return;
  }
  // Rank the candidates by mean_k Q_k(s, a) on [s, a].
  w.cin.resize(size_t(R * (dc + D))), w.q.assign(size_t(R), 0.f), w.qk.resize(size_t(R));
  for (int64_t r = 0; r < R; ++r) {
    std::copy(cp + (r / n) * dc, cp + (r / n + 1) * dc, w.cin.data() + r * (dc + D));
    std::copy(x.begin() + r * D, x.begin() + (r + 1) * D, w.cin.data() + r * (dc + D) + dc);
  }
  for (const auto& head : heads_) {
    head.forward(w.cin.data(), R, w.qk.data(), w.scratch);
    for (int64_t r = 0; r < R; ++r) w.q[size_t(r)] += w.qk[size_t(r)];
  }
  for (int64_t b = 0; b < B; ++b) {
    int64_t best = 0;
    for (int64_t j = 1; j < n; ++j)
      if (w.q[size_t(b * n + j)] > w.q[size_t(b * n + best)]) best = j;
    std::copy(x.begin() + (b * n + best) * D, x.begin() + (b * n + best + 1) * D, op + b * D);
  }
}

}  // namespace otql
