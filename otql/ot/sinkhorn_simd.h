// The Sinkhorn solver's hot pass, written with x86 intrinsics (AVX-512 and AVX2+FMA), picked
// once at run time; the portable loop in sinkhorn.cpp is the fallback and the reference.
//
// Why intrinsics: the pass is bound by FMA latency in its row dot products. GCC's
// `#pragma omp simd reduction` keeps one vector accumulator per row (4 dependency chains for
// a block of 4 rows), where two per row keep both FMA pipes busy: 5.0 → 3.5 µs per pass for a
// 256 × 256 kernel on the AMD EPYC of BENCHMARKS.md (a standalone loop, measured 2026-12-18).
// No torch here: this file compiles in a second.
#pragma once

namespace otql::sinkhorn_simd {

// One fused Sinkhorn iteration over the row-major n×m kernel K: u_i = a_i / (K v)_i, then
// w = Kᵀ u. Returns false if a row sum was not positive or a u_i overflowed. Null when this
// CPU (or the compiler) has neither AVX-512 nor AVX2+FMA.
using FusedRowPass = bool (*)(const float* K, const float* a, const float* v, float* u, float* w, int n, int m);
FusedRowPass fused_row_pass();

// The solver's start (see init_rows in sinkhorn.cpp), a first row update from v = 1: per row i,
// mn = min_j C_ij, K_ij = e^{inv·(mn − C_ij)} (left unscaled), F_i = inv·mn, u_i = a_i / s_i
// with s_i = Σ_j K_ij, and w = Kᵀu. The exponentials through AVX-512's scalef (the same
// reduction and polynomial as fm::exp, within 5e-7); rows in blocks of 4: 26.7 → 15.8 µs at
// 256 × 256 in a standalone loop. Returns false if C holds a NaN or ±Inf. Null without AVX-512.
using InitRows = bool (*)(float* K, const float* C, float inv, float* F, const float* a, float* u, float* w, int n,
                          int m);
InitRows init_rows();

// "avx512", "avx2" or "portable": what fused_row_pass() picked (for the machine line and tests).
const char* fused_row_pass_isa();

}  // namespace otql::sinkhorn_simd
