// Exact optimal transport between two uniform point sets of equal size n: the optimal plan is a
// permutation (Birkhoff), found by the Hungarian algorithm (shortest augmenting paths, O(n³)).
// Used by tests as the ε → 0 reference of Sinkhorn and as the `exact` coupling option.
#pragma once

#include <torch/torch.h>

#include <vector>

namespace otql {

// cost: n×n row-major doubles. Returns perm with row i assigned to column perm[i].
std::vector<int> hungarian(const std::vector<double>& cost, int n);

// Batched: cost [B,n,n] (any float dtype, CPU or not) → assignment [B,n] int64 on cost's device.
torch::Tensor exact_assignment(const torch::Tensor& cost);

// Total cost Σ_i C[i, perm[i]] / n of an assignment (the OT cost with uniform weights).
double assignment_cost(const std::vector<double>& cost, int n, const std::vector<int>& perm);

}  // namespace otql
