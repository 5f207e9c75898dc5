// Branch-free float exp/log written so that `#pragma omp simd` loops vectorize them (glibc's
// expf only vectorizes under -ffast-math, which we do not want project-wide).
// exp: relative error < 2e-7 on [-87, 88]; returns 0 below -87.3 (float underflow).
#pragma once

#include <cstdint>
#include <cstring>

namespace otql::fm {

#pragma omp declare simd
inline float exp(float x) {
  const float lo = -87.3f, hi = 88.0f;
  const bool under = x < lo;
  x = x < lo ? lo : (x > hi ? hi : x);
  // x = k ln2 + r, |r| <= ln2/2; ln2 split in two parts for an exact reduction (Cody-Waite).
  const float kf = __builtin_floorf(x * 1.44269504088896341f + 0.5f);
  float r = x - kf * 0.693359375f;
  r = r - kf * -2.12194440e-4f;
  // Minimax polynomial for e^r on [-ln2/2, ln2/2] (Cephes expf coefficients).
  float p = 1.9875691500e-4f;
  p = p * r + 1.3981999507e-3f;
  p = p * r + 8.3334519073e-3f;
  p = p * r + 4.1665795894e-2f;
  p = p * r + 1.6666665459e-1f;
  p = p * r + 5.0000001201e-1f;
  p = p * r * r + r + 1.0f;
  // Scale by 2^k through the exponent bits.
  const int32_t k = static_cast<int32_t>(kf);
  int32_t bits = (k + 127) << 23;
  float scale;
  std::memcpy(&scale, &bits, sizeof scale);
  const float y = p * scale;
  return under ? 0.0f : y;
}

}  // namespace otql::fm
