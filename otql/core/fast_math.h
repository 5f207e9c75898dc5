// Branch-free float exp written so that `#pragma omp simd` loops vectorize it (glibc's expf
// only vectorizes under -ffast-math, which we do not want project-wide). Selects are written
// as arithmetic and the exponent is built with a bit cast, so GCC if-converts the whole body.
// Relative error < 2e-7 on [-87.3, 88]; exactly 0 below -87.3 (where float underflows). And erf
// (for GELU) built on it.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>

namespace otql::fm {

// min / max by value, for `#pragma omp simd` loops: GCC 12 does not vectorize std::min/std::max
// there (they return a reference: "control flow in loop"), but does this form. NaN handling as
// std::min(a, b) / std::max(a, b): a NaN in b is ignored, one in a propagates.
inline float min(float a, float b) { return b < a ? b : a; }
inline float max(float a, float b) { return a < b ? b : a; }

inline float exp(float x) {
  const float x0 = x;
  x = std::min(std::max(x, -87.3f), 88.0f);
  // x = k ln2 + r, |r| <= ln2/2; ln2 split in two parts for an exact reduction (Cody-Waite).
  // Round to nearest with the 1.5·2^23 trick (no floorf call, which would block vectorization).
  const float kf = (x * 1.44269504088896341f + 12582912.0f) - 12582912.0f;
  float r = x - kf * 0.693359375f;
  r = r - kf * -2.12194440e-4f;
  // Polynomial for e^r on [-ln2/2, ln2/2] (Cephes expf coefficients).
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * r * r + r + 1.0f;
  // 2^k through the exponent bits.
  // Shifted as unsigned: below x = −87.3 the biased exponent is negative and a signed left shift
  // is undefined (UBSan); the bits are the same, and the select below discards that lane anyway.
  const int32_t bits = static_cast<int32_t>(static_cast<uint32_t>(static_cast<int32_t>(kf) + 127) << 23);
  const float e = p * __builtin_bit_cast(float, bits);
  // Written as `c ? e : 0`: GCC 12 if-converts this form, but not `e * (c ? 1 : 0)` (that
  // loop stayed scalar, "control flow in loop", on SSE2 and AVX2 alike).
  return x0 >= -87.3f ? e : 0.0f;
}

// erf by Abramowitz & Stegun 7.1.28, 1 − (1 + a₁x + … + a₆x⁶)^−16 (|error| ≤ 3e-7), branch-free
// so that it vectorizes: a degree-6 polynomial, four squarings and one division, half the time
// of 7.1.26's exp-based form (|error| 1.5e-7) that it replaced (0.18 against 0.35 ns per value
// in a 256-wide GELU row on AVX-512; GELU's largest error on [−8, 8] 8.7e-7 against 4.6e-7,
// both below a float ulp at 8). Past |x| ≈ 20 the power overflows to inf and 1/inf gives
// erf = ±1 exactly. The sign goes through fabs/copysign, not a select: GCC vectorized the
// select only for AVX-512 (masks), and the scalar AVX2 GELU took a third of a 4×512 act (perf).
inline float erf(float x) {
  const float a = std::fabs(x);
  float p = 0.0000430638f;
  p = p * a + 0.0002765672f;
  p = p * a + 0.0001520143f;
  p = p * a + 0.0092705272f;
  p = p * a + 0.0422820123f;
  p = p * a + 0.0705230784f;
  p = p * a + 1.f;
  p = p * p, p = p * p, p = p * p, p = p * p;
  return std::copysign(1.f - 1.f / p, x);
}

}  // namespace otql::fm
