#include "otql/ot/sinkhorn_simd.h"

#include <cmath>
#include <cstdint>
#include <limits>

#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define OTQL_SINKHORN_X86 1
#include <immintrin.h>
#endif

namespace otql::sinkhorn_simd {

#ifdef OTQL_SINKHORN_X86
// GCC 12 reports the _mm512_undefined_*() passthrough inside min/max/scalef/roundscale/extract as
// "may be used uninitialized" once the row loops are unrolled: a false positive of the headers.
#pragma GCC diagnostic push
#pragma GCC diagnostic ignored "-Wmaybe-uninitialized"
#pragma GCC diagnostic ignored "-Wuninitialized"
namespace {

constexpr float kFloatMax = std::numeric_limits<float>::max();

// ---- AVX-512: 16 floats per vector, the tail of a row through a mask ------------------------
// Rows go in blocks of 4 (u_i needs the whole row i before the axpy into w can start); each row's
// dot product keeps two accumulators, so 8 chains hide the FMA latency. The blocks are software
// pipelined: one loop over the columns does block k's axpy into w (its rows just loaded, in L1)
// and block k+1's dot products, so the reductions and divisions that end a block overlap the
// next block's loads instead of stalling between two loops. Every sum keeps the order of the
// unpipelined pass (chunk pairs into s/t, a lone full chunk and the masked tail into s; the axpy
// as (u0·K0 + u2·K2) + (u1·K1 + u3·K3) added to w), so its results are the same bits.

// w += U · K_i for one row (the rows outside blocks of 4, in the pass and in the start).
__attribute__((target("avx512f"))) inline void row_axpy(__m512 U, const float* Ki, float* w, int m) {
  const int m16 = m & ~15;
  const __mmask16 tail = static_cast<__mmask16>((1u << (m - m16)) - 1u);
  for (int j = 0; j < m16; j += 16)
    _mm512_storeu_ps(w + j, _mm512_fmadd_ps(U, _mm512_loadu_ps(Ki + j), _mm512_loadu_ps(w + j)));
  if (m16 < m)
    _mm512_mask_storeu_ps(w + m16, tail,
                          _mm512_fmadd_ps(U, _mm512_maskz_loadu_ps(tail, Ki + m16), _mm512_maskz_loadu_ps(tail, w + m16)));
}

// Block dot products: chunk c of 16 columns accumulates into s (even c below m & ~31, and every
// chunk from there on) or t (odd c below m & ~31).
struct Dots4 {
  __m512 s0, s1, s2, s3, t0, t1, t2, t3;
};

__attribute__((target("avx512f"))) inline void dots_zero(Dots4& d) {
  d.s0 = d.s1 = d.s2 = d.s3 = d.t0 = d.t1 = d.t2 = d.t3 = _mm512_setzero_ps();
}

// Block k's axpy on one chunk of 16 columns: w += (u0·K0 + u2·K2) + (u1·K1 + u3·K3).
__attribute__((target("avx512f"))) inline void axpy_chunk(const float* K0, const float* K1, const float* K2,
                                                          const float* K3, __m512 U0, __m512 U1, __m512 U2, __m512 U3,
                                                          float* w, int j) {
  __m512 x = _mm512_mul_ps(U0, _mm512_loadu_ps(K0 + j));
  __m512 y = _mm512_mul_ps(U1, _mm512_loadu_ps(K1 + j));
  x = _mm512_fmadd_ps(U2, _mm512_loadu_ps(K2 + j), x);
  y = _mm512_fmadd_ps(U3, _mm512_loadu_ps(K3 + j), y);
  _mm512_storeu_ps(w + j, _mm512_add_ps(_mm512_loadu_ps(w + j), _mm512_add_ps(x, y)));
}

__attribute__((target("avx512f"))) inline void axpy_tail(const float* K0, const float* K1, const float* K2,
                                                         const float* K3, __m512 U0, __m512 U1, __m512 U2, __m512 U3,
                                                         float* w, int j, __mmask16 tail) {
  __m512 x = _mm512_mul_ps(U0, _mm512_maskz_loadu_ps(tail, K0 + j));
  __m512 y = _mm512_mul_ps(U1, _mm512_maskz_loadu_ps(tail, K1 + j));
  x = _mm512_fmadd_ps(U2, _mm512_maskz_loadu_ps(tail, K2 + j), x);
  y = _mm512_fmadd_ps(U3, _mm512_maskz_loadu_ps(tail, K3 + j), y);
  _mm512_mask_storeu_ps(w + j, tail, _mm512_add_ps(_mm512_maskz_loadu_ps(tail, w + j), _mm512_add_ps(x, y)));
}

// u for a block from its dot products; false if a row sum was not positive or u overflowed.
__attribute__((target("avx512f"))) inline bool finish_block(const Dots4& d, const float* a, float* u) {
  const float d0 = _mm512_reduce_add_ps(_mm512_add_ps(d.s0, d.t0)), d1 = _mm512_reduce_add_ps(_mm512_add_ps(d.s1, d.t1));
  const float d2 = _mm512_reduce_add_ps(_mm512_add_ps(d.s2, d.t2)), d3 = _mm512_reduce_add_ps(_mm512_add_ps(d.s3, d.t3));
  const float u0 = a[0] / d0, u1 = a[1] / d1, u2 = a[2] / d2, u3 = a[3] / d3;
  u[0] = u0, u[1] = u1, u[2] = u2, u[3] = u3;
  return (d0 > 0) & (d1 > 0) & (d2 > 0) & (d3 > 0) & (u0 <= kFloatMax) & (u1 <= kFloatMax) & (u2 <= kFloatMax) &
         (u3 <= kFloatMax);
}

// One column pass over the block at row i: the dot products of rows i..i+3 (D), and, when
// `axpy`, block i−4's axpy into w with multipliers U0..U3 (rows P0..P3).
template <bool axpy>
__attribute__((target("avx512f"))) inline void block_columns(const float* K, const float* v, float* w, int i, int m,
                                                             Dots4& D, const float* P0, __m512 U0, __m512 U1,
                                                             __m512 U2, __m512 U3) {
  const int m16 = m & ~15, m32 = m & ~31;
  const __mmask16 tail = static_cast<__mmask16>((1u << (m - m16)) - 1u);
  const float* K0 = K + int64_t(i) * m;
  const float *K1 = K0 + m, *K2 = K1 + m, *K3 = K2 + m;
  const float *P1 = P0 + m, *P2 = P1 + m, *P3 = P2 + m;
  int j = 0;
  for (; j < m32; j += 32) {
    const __m512 va = _mm512_loadu_ps(v + j), vb = _mm512_loadu_ps(v + j + 16);
    D.s0 = _mm512_fmadd_ps(_mm512_loadu_ps(K0 + j), va, D.s0), D.t0 = _mm512_fmadd_ps(_mm512_loadu_ps(K0 + j + 16), vb, D.t0);
    D.s1 = _mm512_fmadd_ps(_mm512_loadu_ps(K1 + j), va, D.s1), D.t1 = _mm512_fmadd_ps(_mm512_loadu_ps(K1 + j + 16), vb, D.t1);
    D.s2 = _mm512_fmadd_ps(_mm512_loadu_ps(K2 + j), va, D.s2), D.t2 = _mm512_fmadd_ps(_mm512_loadu_ps(K2 + j + 16), vb, D.t2);
    D.s3 = _mm512_fmadd_ps(_mm512_loadu_ps(K3 + j), va, D.s3), D.t3 = _mm512_fmadd_ps(_mm512_loadu_ps(K3 + j + 16), vb, D.t3);
    if (axpy) {
      axpy_chunk(P0, P1, P2, P3, U0, U1, U2, U3, w, j);
      axpy_chunk(P0, P1, P2, P3, U0, U1, U2, U3, w, j + 16);
    }
  }
  if (j < m16) {  // one full chunk left
    const __m512 va = _mm512_loadu_ps(v + j);
    D.s0 = _mm512_fmadd_ps(_mm512_loadu_ps(K0 + j), va, D.s0);
    D.s1 = _mm512_fmadd_ps(_mm512_loadu_ps(K1 + j), va, D.s1);
    D.s2 = _mm512_fmadd_ps(_mm512_loadu_ps(K2 + j), va, D.s2);
    D.s3 = _mm512_fmadd_ps(_mm512_loadu_ps(K3 + j), va, D.s3);
    if (axpy) axpy_chunk(P0, P1, P2, P3, U0, U1, U2, U3, w, j);
    j += 16;
  }
  if (j < m) {  // the masked tail
    const __m512 va = _mm512_maskz_loadu_ps(tail, v + j);
    D.s0 = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail, K0 + j), va, D.s0);
    D.s1 = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail, K1 + j), va, D.s1);
    D.s2 = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail, K2 + j), va, D.s2);
    D.s3 = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(tail, K3 + j), va, D.s3);
    if (axpy) axpy_tail(P0, P1, P2, P3, U0, U1, U2, U3, w, j, tail);
  }
}

// The last block's axpy alone (no next block to overlap with).
__attribute__((target("avx512f"))) inline void block_axpy(const float* P0, int m, __m512 U0, __m512 U1, __m512 U2,
                                                          __m512 U3, float* w) {
  const int m16 = m & ~15;
  const __mmask16 tail = static_cast<__mmask16>((1u << (m - m16)) - 1u);
  const float *P1 = P0 + m, *P2 = P1 + m, *P3 = P2 + m;
  for (int j = 0; j < m16; j += 16) axpy_chunk(P0, P1, P2, P3, U0, U1, U2, U3, w, j);
  if (m16 < m) axpy_tail(P0, P1, P2, P3, U0, U1, U2, U3, w, m16, tail);
}

__attribute__((target("avx512f"))) bool pass_avx512(const float* K, const float* a, const float* v, float* u,
                                                    float* w, int n, int m) {
  const int m16 = m & ~15;
  const __mmask16 tail = static_cast<__mmask16>((1u << (m - m16)) - 1u);
  for (int j = 0; j < m; ++j) w[j] = 0;
  bool ok = true;
  const int blocks = n / 4;
  Dots4 D;
  if (blocks > 0) {  // block 0's dot products, with nothing to overlap
    dots_zero(D);
    const __m512 z = _mm512_setzero_ps();
    block_columns<false>(K, v, w, 0, m, D, K, z, z, z, z);
    ok &= finish_block(D, a, u);
  }
  for (int b = 0; b < blocks; ++b) {
    const int i = 4 * b;
    const float* P0 = K + int64_t(i) * m;
    const __m512 U0 = _mm512_set1_ps(u[i]), U1 = _mm512_set1_ps(u[i + 1]), U2 = _mm512_set1_ps(u[i + 2]),
                 U3 = _mm512_set1_ps(u[i + 3]);
    if (b + 1 < blocks) {
      dots_zero(D);
      block_columns<true>(K, v, w, i + 4, m, D, P0, U0, U1, U2, U3);
      ok &= finish_block(D, a + i + 4, u + i + 4);
    } else {
      block_axpy(P0, m, U0, U1, U2, U3, w);
    }
  }
  for (int i = 4 * blocks; i < n; ++i) {  // the last n % 4 rows, one at a time
    const float* Ki = K + int64_t(i) * m;
    __m512 s = _mm512_setzero_ps();
    for (int j = 0; j < m; j += 16) {
      const __mmask16 mk = j + 16 <= m ? __mmask16(0xFFFF) : tail;
      s = _mm512_fmadd_ps(_mm512_maskz_loadu_ps(mk, Ki + j), _mm512_maskz_loadu_ps(mk, v + j), s);
    }
    const float d = _mm512_reduce_add_ps(s);
    const float ui = a[i] / d;
    ok &= (d > 0) & (ui <= kFloatMax);
    u[i] = ui;
    row_axpy(_mm512_set1_ps(ui), Ki, w, m);
  }
  return ok;
}

// e^x for x <= 0 (the caller guarantees it): fm::exp's Cody-Waite reduction and polynomial, with
// 2^k applied by scalef (no clamp-and-select, no bit tricks). Below −104 the result is 0 (a
// float denormal at most, flushed by the solver's FTZ mode).
__attribute__((target("avx512f"))) inline __m512 exp_nonpositive(__m512 x) {
  x = _mm512_max_ps(x, _mm512_set1_ps(-104.f));
  const __m512 kf = _mm512_roundscale_ps(_mm512_mul_ps(x, _mm512_set1_ps(1.44269504088896341f)),
                                         _MM_FROUND_TO_NEAREST_INT | _MM_FROUND_NO_EXC);
  __m512 r = _mm512_fnmadd_ps(kf, _mm512_set1_ps(0.693359375f), x);
  r = _mm512_fnmadd_ps(kf, _mm512_set1_ps(-2.12194440e-4f), r);
  __m512 p = _mm512_set1_ps(1.9875691500e-4f);
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.3981999507e-3f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(8.3334519073e-3f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(4.1665795894e-2f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(1.6666665459e-1f));
  p = _mm512_fmadd_ps(p, r, _mm512_set1_ps(5.0000001201e-1f));
  p = _mm512_fmadd_ps(p, _mm512_mul_ps(r, r), _mm512_add_ps(r, _mm512_set1_ps(1.f)));
  return _mm512_scalef_ps(p, kf);
}

// One row of the start (the rows that do not fill a block of 4).
__attribute__((target("avx512f"))) inline void init_row(float* Ki, const float* Ci, float inv, float* F, float a,
                                                        float* u, float* w, int m, __m512& probe) {
  const int m16 = m & ~15;
  const __mmask16 tail = static_cast<__mmask16>((1u << (m - m16)) - 1u);
  const __m512 vinv = _mm512_set1_ps(inv);
  __m512 mnv = _mm512_set1_ps(kFloatMax);
  for (int j = 0; j < m16; j += 16) {
    const __m512 c = _mm512_loadu_ps(Ci + j);
    mnv = _mm512_min_ps(mnv, c);
    probe = _mm512_add_ps(probe, _mm512_sub_ps(c, c));
  }
  if (m16 < m) {
    const __m512 c = _mm512_maskz_loadu_ps(tail, Ci + m16);
    mnv = _mm512_mask_min_ps(mnv, tail, mnv, c);
    probe = _mm512_add_ps(probe, _mm512_sub_ps(c, c));
  }
  const float mn = _mm512_reduce_min_ps(mnv);
  const __m512 vmn = _mm512_set1_ps(mn);
  __m512 s = _mm512_setzero_ps();
  for (int j = 0; j < m16; j += 16) {
    const __m512 e = exp_nonpositive(_mm512_mul_ps(vinv, _mm512_sub_ps(vmn, _mm512_loadu_ps(Ci + j))));
    _mm512_storeu_ps(Ki + j, e);
    s = _mm512_add_ps(s, e);
  }
  if (m16 < m) {
    const __m512 x = _mm512_mul_ps(vinv, _mm512_sub_ps(vmn, _mm512_maskz_loadu_ps(tail, Ci + m16)));
    const __m512 e = _mm512_maskz_mov_ps(tail, exp_nonpositive(x));
    _mm512_mask_storeu_ps(Ki + m16, tail, e);
    s = _mm512_add_ps(s, e);
  }
  const float ui = a / _mm512_reduce_add_ps(s);
  row_axpy(_mm512_set1_ps(ui), Ki, w, m);
  *F = inv * mn, *u = ui;
}

// The start with K left unscaled (K_ij = e^{inv·(mn_i − C_ij)}, F_i = inv·mn_i) and the row
// scaling carried by u_i = a_i / s_i instead: the same plan diag(u) K diag(v), one store of K
// fewer (19.5 → 17.0 µs at 256 × 256 in a standalone loop). Rows in blocks of 4, each of the
// three column loops (row minimum and NaN probe; exponentials and row sum; column sums w = Kᵀu)
// interleaving the 4 rows, so the per-row reductions and the division between the loops
// overlap: one row at a time, their latencies set the pace (→ 15.8 µs with the scaled K). w
// takes its rows in order, as init_row does.
__attribute__((target("avx512f"))) bool init_avx512(float* K, const float* C, float inv, float* F, const float* a,
                                                    float* u, float* w, int n, int m) {
  const int m16 = m & ~15;
  const __mmask16 tail = static_cast<__mmask16>((1u << (m - m16)) - 1u);
  for (int j = 0; j < m; ++j) w[j] = 0;
  // One probe per row of a block (sums x − x: NaN exactly when C holds a NaN or ±Inf), so the
  // 4 rows' adds are not one dependency chain.
  __m512 probe[4] = {_mm512_setzero_ps(), _mm512_setzero_ps(), _mm512_setzero_ps(), _mm512_setzero_ps()};
  const __m512 vinv = _mm512_set1_ps(inv);
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    const float* Cr[4] = {C + int64_t(i) * m, C + int64_t(i + 1) * m, C + int64_t(i + 2) * m, C + int64_t(i + 3) * m};
    float* Kr[4] = {K + int64_t(i) * m, K + int64_t(i + 1) * m, K + int64_t(i + 2) * m, K + int64_t(i + 3) * m};
    __m512 mnv[4], vmn[4], s[4], U[4];
    float mn[4];
#pragma GCC unroll 4
    for (int r = 0; r < 4; ++r) mnv[r] = _mm512_set1_ps(kFloatMax);
    for (int j = 0; j < m16; j += 16)
#pragma GCC unroll 4
      for (int r = 0; r < 4; ++r) {
        const __m512 c = _mm512_loadu_ps(Cr[r] + j);
        mnv[r] = _mm512_min_ps(mnv[r], c);
        probe[r] = _mm512_add_ps(probe[r], _mm512_sub_ps(c, c));
      }
    if (m16 < m)
#pragma GCC unroll 4
      for (int r = 0; r < 4; ++r) {
        const __m512 c = _mm512_maskz_loadu_ps(tail, Cr[r] + m16);
        mnv[r] = _mm512_mask_min_ps(mnv[r], tail, mnv[r], c);
        probe[r] = _mm512_add_ps(probe[r], _mm512_sub_ps(c, c));
      }
#pragma GCC unroll 4
    for (int r = 0; r < 4; ++r) {
      mn[r] = _mm512_reduce_min_ps(mnv[r]);
      vmn[r] = _mm512_set1_ps(mn[r]);
      s[r] = _mm512_setzero_ps();
    }
    for (int j = 0; j < m16; j += 16)
#pragma GCC unroll 4
      for (int r = 0; r < 4; ++r) {
        const __m512 e = exp_nonpositive(_mm512_mul_ps(vinv, _mm512_sub_ps(vmn[r], _mm512_loadu_ps(Cr[r] + j))));
        _mm512_storeu_ps(Kr[r] + j, e);
        s[r] = _mm512_add_ps(s[r], e);
      }
    if (m16 < m)
#pragma GCC unroll 4
      for (int r = 0; r < 4; ++r) {
        const __m512 x = _mm512_mul_ps(vinv, _mm512_sub_ps(vmn[r], _mm512_maskz_loadu_ps(tail, Cr[r] + m16)));
        const __m512 e = _mm512_maskz_mov_ps(tail, exp_nonpositive(x));
        _mm512_mask_storeu_ps(Kr[r] + m16, tail, e);
        s[r] = _mm512_add_ps(s[r], e);
      }
#pragma GCC unroll 4
    for (int r = 0; r < 4; ++r) {
      u[i + r] = a[i + r] / _mm512_reduce_add_ps(s[r]);
      U[r] = _mm512_set1_ps(u[i + r]);
      F[i + r] = inv * mn[r];
    }
    for (int j = 0; j < m16; j += 16) {
      __m512 acc = _mm512_loadu_ps(w + j);
#pragma GCC unroll 4
      for (int r = 0; r < 4; ++r) acc = _mm512_fmadd_ps(U[r], _mm512_loadu_ps(Kr[r] + j), acc);
      _mm512_storeu_ps(w + j, acc);
    }
    if (m16 < m) {
      __m512 acc = _mm512_maskz_loadu_ps(tail, w + m16);
#pragma GCC unroll 4
      for (int r = 0; r < 4; ++r) acc = _mm512_fmadd_ps(U[r], _mm512_maskz_loadu_ps(tail, Kr[r] + m16), acc);
      _mm512_mask_storeu_ps(w + m16, tail, acc);
    }
  }
  for (; i < n; ++i) init_row(K + int64_t(i) * m, C + int64_t(i) * m, inv, F + i, a[i], u + i, w, m, probe[0]);
  const __m512 all = _mm512_add_ps(_mm512_add_ps(probe[0], probe[1]), _mm512_add_ps(probe[2], probe[3]));
  return _mm512_reduce_add_ps(all) == 0.f;
}

// ---- AVX2 + FMA: 8 floats per vector, the tail of a row in scalar code ----------------------
__attribute__((target("avx2,fma"))) inline float hsum256(__m256 x) {
  const __m128 s = _mm_add_ps(_mm256_castps256_ps128(x), _mm256_extractf128_ps(x, 1));
  const __m128 t = _mm_add_ps(s, _mm_movehl_ps(s, s));
  return _mm_cvtss_f32(_mm_add_ss(t, _mm_shuffle_ps(t, t, 1)));
}

__attribute__((target("avx2,fma"))) bool pass_avx2(const float* K, const float* a, const float* v, float* u,
                                                  float* w, int n, int m) {
  const int m8 = m & ~7;
  for (int j = 0; j < m; ++j) w[j] = 0;
  bool ok = true;
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    const float* K0 = K + int64_t(i) * m;
    const float* K1 = K0 + m;
    const float* K2 = K1 + m;
    const float* K3 = K2 + m;
    __m256 s0 = _mm256_setzero_ps(), s1 = s0, s2 = s0, s3 = s0, t0 = s0, t1 = s0, t2 = s0, t3 = s0;
    int j = 0;
    for (; j + 16 <= m; j += 16) {
      const __m256 va = _mm256_loadu_ps(v + j), vb = _mm256_loadu_ps(v + j + 8);
      s0 = _mm256_fmadd_ps(_mm256_loadu_ps(K0 + j), va, s0), t0 = _mm256_fmadd_ps(_mm256_loadu_ps(K0 + j + 8), vb, t0);
      s1 = _mm256_fmadd_ps(_mm256_loadu_ps(K1 + j), va, s1), t1 = _mm256_fmadd_ps(_mm256_loadu_ps(K1 + j + 8), vb, t1);
      s2 = _mm256_fmadd_ps(_mm256_loadu_ps(K2 + j), va, s2), t2 = _mm256_fmadd_ps(_mm256_loadu_ps(K2 + j + 8), vb, t2);
      s3 = _mm256_fmadd_ps(_mm256_loadu_ps(K3 + j), va, s3), t3 = _mm256_fmadd_ps(_mm256_loadu_ps(K3 + j + 8), vb, t3);
    }
    for (; j < m8; j += 8) {
      const __m256 va = _mm256_loadu_ps(v + j);
      s0 = _mm256_fmadd_ps(_mm256_loadu_ps(K0 + j), va, s0);
      s1 = _mm256_fmadd_ps(_mm256_loadu_ps(K1 + j), va, s1);
      s2 = _mm256_fmadd_ps(_mm256_loadu_ps(K2 + j), va, s2);
      s3 = _mm256_fmadd_ps(_mm256_loadu_ps(K3 + j), va, s3);
    }
    float d0 = hsum256(_mm256_add_ps(s0, t0)), d1 = hsum256(_mm256_add_ps(s1, t1));
    float d2 = hsum256(_mm256_add_ps(s2, t2)), d3 = hsum256(_mm256_add_ps(s3, t3));
    for (; j < m; ++j) d0 += K0[j] * v[j], d1 += K1[j] * v[j], d2 += K2[j] * v[j], d3 += K3[j] * v[j];
    const float u0 = a[i] / d0, u1 = a[i + 1] / d1, u2 = a[i + 2] / d2, u3 = a[i + 3] / d3;
    ok &= (d0 > 0) & (d1 > 0) & (d2 > 0) & (d3 > 0) & (u0 <= kFloatMax) & (u1 <= kFloatMax) & (u2 <= kFloatMax) &
          (u3 <= kFloatMax);
    u[i] = u0, u[i + 1] = u1, u[i + 2] = u2, u[i + 3] = u3;
    const __m256 U0 = _mm256_set1_ps(u0), U1 = _mm256_set1_ps(u1), U2 = _mm256_set1_ps(u2), U3 = _mm256_set1_ps(u3);
    for (j = 0; j < m8; j += 8) {
      __m256 x = _mm256_mul_ps(U0, _mm256_loadu_ps(K0 + j));
      __m256 y = _mm256_mul_ps(U1, _mm256_loadu_ps(K1 + j));
      x = _mm256_fmadd_ps(U2, _mm256_loadu_ps(K2 + j), x);
      y = _mm256_fmadd_ps(U3, _mm256_loadu_ps(K3 + j), y);
      _mm256_storeu_ps(w + j, _mm256_add_ps(_mm256_loadu_ps(w + j), _mm256_add_ps(x, y)));
    }
    for (; j < m; ++j) w[j] += (u0 * K0[j] + u1 * K1[j]) + (u2 * K2[j] + u3 * K3[j]);
  }
  for (; i < n; ++i) {
    const float* Ki = K + int64_t(i) * m;
    __m256 s = _mm256_setzero_ps();
    int j = 0;
    for (; j < m8; j += 8) s = _mm256_fmadd_ps(_mm256_loadu_ps(Ki + j), _mm256_loadu_ps(v + j), s);
    float d = hsum256(s);
    for (; j < m; ++j) d += Ki[j] * v[j];
    const float ui = a[i] / d;
    ok &= (d > 0) & (ui <= kFloatMax);
    u[i] = ui;
    const __m256 U = _mm256_set1_ps(ui);
    for (j = 0; j < m8; j += 8)
      _mm256_storeu_ps(w + j, _mm256_fmadd_ps(U, _mm256_loadu_ps(Ki + j), _mm256_loadu_ps(w + j)));
    for (; j < m; ++j) w[j] += ui * Ki[j];
  }
  return ok;
}

struct Choice {
  FusedRowPass pass = nullptr;
  InitRows init = nullptr;
  const char* isa = "portable";
};

Choice choose() {
  __builtin_cpu_init();
  if (__builtin_cpu_supports("avx512f")) return {pass_avx512, init_avx512, "avx512"};
  if (__builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma")) return {pass_avx2, nullptr, "avx2"};
  return {};
}

const Choice& chosen() {
  static const Choice c = choose();
  return c;
}

}  // namespace
#pragma GCC diagnostic pop

FusedRowPass fused_row_pass() { return chosen().pass; }
InitRows init_rows() { return chosen().init; }
const char* fused_row_pass_isa() { return chosen().isa; }

#else

FusedRowPass fused_row_pass() { return nullptr; }
InitRows init_rows() { return nullptr; }
const char* fused_row_pass_isa() { return "portable"; }

#endif

}  // namespace otql::sinkhorn_simd
