#include "envs/manip/plan/smoothing.h"

#include <cmath>

namespace otql::manip::plan {

std::vector<double> gaussian_kernel(double sigma, double truncate) {
  if (!(sigma > 0)) return {1.0};
  const int r = int(truncate * sigma + 0.5);  // scipy _gaussian_filter1d: radius = int(truncate * sd + 0.5)
  std::vector<double> w(size_t(2 * r + 1));
  double sum = 0;
  for (int k = -r; k <= r; ++k) sum += w[size_t(k + r)] = std::exp(-0.5 * double(k) * double(k) / (sigma * sigma));
  for (auto& v : w) v /= sum;
  return w;
}

int reflect_index(int i, int n) {
  // Half-sample symmetric: period 2n, the second half mirrored.
  const int p = 2 * n;
  i %= p;
  if (i < 0) i += p;
  return i < n ? i : p - 1 - i;
}

std::vector<double> gaussian_filter1d(const std::vector<double>& x, double sigma, double truncate) {
  const int n = int(x.size());
  if (n == 0) return {};
  const auto w = gaussian_kernel(sigma, truncate);
  const int r = int(w.size() / 2);
  std::vector<double> y(x.size(), 0.0);
  for (int i = 0; i < n; ++i) {
    double s = 0;
    for (int k = -r; k <= r; ++k) s += w[size_t(k + r)] * x[size_t(reflect_index(i + k, n))];
    y[size_t(i)] = s;
  }
  return y;
}

}  // namespace otql::manip::plan
