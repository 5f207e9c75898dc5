// The temporal smoothing of the plan noise: a 1-D Gaussian filter with the semantics of
// scipy.ndimage.gaussian_filter1d(x, sigma) as OGBench calls it (plan_oracle.py:98; scipy's
// defaults: order 0, mode 'reflect', truncate 4.0): the kernel exp(−k²/(2σ²)) for
// k = −r…r with r = int(truncate·σ + 0.5), normalized to sum 1, correlated with the signal
// whose edges are extended by half-sample reflection (d c b a | a b c d | d c b a).
// σ 0.5 gives r 2 and weights 0.78657, 0.10645, 0.00026 (centre, ±1, ±2).
#pragma once

#include <vector>

namespace otql::manip::plan {

// The normalized kernel, index k + r for offset k; σ ≤ 0: the identity {1}.
std::vector<double> gaussian_kernel(double sigma, double truncate = 4.0);
// x filtered (same length); an empty x stays empty.
std::vector<double> gaussian_filter1d(const std::vector<double>& x, double sigma, double truncate = 4.0);
// Index i of a signal of length n under 'reflect' extension (any i; n ≥ 1).
int reflect_index(int i, int n);

}  // namespace otql::manip::plan
