#include "otql/ot/exact_ot.h"

#include <limits>
#include <stdexcept>

namespace otql {

std::vector<int> hungarian(const std::vector<double>& cost, int n) {
  if (n <= 0 || cost.size() != size_t(n) * n) throw std::invalid_argument("hungarian: cost must be n×n");
  const double inf = std::numeric_limits<double>::infinity();
  // 1-based potentials u (rows), v (columns); match[j] = row matched to column j (0 = none).
  std::vector<double> u(n + 1, 0), v(n + 1, 0), minv(n + 1);
  std::vector<int> match(n + 1, 0), way(n + 1, 0);
  std::vector<char> used(n + 1);
  for (int i = 1; i <= n; ++i) {
    match[0] = i;
    int j0 = 0;
    std::fill(minv.begin(), minv.end(), inf);
    std::fill(used.begin(), used.end(), 0);
    // Grow a shortest-path tree from row i until it reaches a free column.
    do {
      used[j0] = 1;
      const int i0 = match[j0];
      double delta = inf;
      int j1 = 0;
      const double* row = cost.data() + size_t(i0 - 1) * n;
      for (int j = 1; j <= n; ++j) {
        if (used[j]) continue;
        const double cur = row[j - 1] - u[i0] - v[j];
        if (cur < minv[j]) minv[j] = cur, way[j] = j0;
        if (minv[j] < delta) delta = minv[j], j1 = j;
      }
      for (int j = 0; j <= n; ++j) {
        if (used[j]) u[match[j]] += delta, v[j] -= delta;
        else minv[j] -= delta;
      }
      j0 = j1;
    } while (match[j0] != 0);
    // Augment along the path.
    do {
      const int j1 = way[j0];
      match[j0] = match[j1];
      j0 = j1;
    } while (j0);
  }
  std::vector<int> perm(n);
  for (int j = 1; j <= n; ++j) perm[match[j] - 1] = j - 1;
  return perm;
}

torch::Tensor exact_assignment(const torch::Tensor& cost) {
  TORCH_CHECK(cost.dim() == 3 && cost.size(1) == cost.size(2), "exact_assignment: cost must be [B,n,n]");
  const auto C = cost.detach().to(torch::kCPU, torch::kDouble).contiguous();
  const int64_t B = C.size(0);
  const int n = int(C.size(1));
  auto out = torch::empty({B, n}, torch::kLong);
  at::parallel_for(0, B, 1, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      const double* p = C.data_ptr<double>() + b * int64_t(n) * n;
      const auto perm = hungarian(std::vector<double>(p, p + int64_t(n) * n), n);
      for (int i = 0; i < n; ++i) out.data_ptr<int64_t>()[b * n + i] = perm[i];
    }
  });
  return out.to(cost.device());
}

double assignment_cost(const std::vector<double>& cost, int n, const std::vector<int>& perm) {
  double s = 0;
  for (int i = 0; i < n; ++i) s += cost[size_t(i) * n + perm[i]];
  return s / n;
}

}  // namespace otql
