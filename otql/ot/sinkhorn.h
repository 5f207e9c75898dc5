// Batched entropic optimal transport (Sinkhorn) over LibTorch tensors.
//
//   min_Γ <C, Γ> − ε H(Γ)   s.t.  Γ 1 = a,  Γᵀ 1 = b,   for B problems at once.
//
// Inputs: cost [B,n,m], log-weights log_a [B,n] and log_b [B,m] (−inf = zero weight; each side
// is normalized to mass 1). ε is absolute or relative to the mean or max of each cost matrix.
// Outputs: the plan Γ [B,n,m] (optionally its log), dual potentials with
// Γ_ij = exp((f_i + g_j − C_ij)/ε), and per problem the iterations used, the final L1 marginal
// error and whether it met the tolerance. Never NaN/Inf: a problem that does not converge is
// reported (counted and warned once per process) and the best plan seen is returned.
//
// CPU tensors take a hand-written kernel-domain solver with absorption into log potentials
// (stabilized Sinkhorn, Schmitzer 2019): one fused pass over K per iteration, no allocation
// inside the loop, problems spread over LibTorch's intra-op threads. Other devices (CUDA) take
// a log-domain solver made of tensor ops, which is also the reference for the tests.
#pragma once

#include <torch/torch.h>

namespace otql {

enum class EpsMode { Absolute, RelativeMean, RelativeMax };
// Stopping rule on the marginal violation: L1 (default) or L2 (POT's rule, for side-by-side runs).
enum class StopNorm { L1, L2 };

struct SinkhornOptions {
  double eps = 0.05;
  EpsMode eps_mode = EpsMode::RelativeMean;
  double tol = 1e-5;        // on the marginal error (masses sum to 1)
  StopNorm stop_norm = StopNorm::L1;
  int check_every = 10;     // iterations between marginal-error checks
  int check_phase = 0;      // iteration `it` (1-based) is checked when it % check_every == check_phase
                            // (0: 10, 20, …; 1: 1, 11, 21, … as POT's ot.sinkhorn checks)
  int max_iter = 1000;
  bool log_plan = false;    // return log Γ instead of Γ (−inf where a weight is zero)
  bool force_generic = false;  // use the tensor-op solver on CPU too (tests, reference)
};

struct SinkhornResult {
  torch::Tensor plan;          // [B,n,m] Γ, or log Γ if options.log_plan
  torch::Tensor f, g;          // [B,n], [B,m] dual potentials
  torch::Tensor eps;           // [B] absolute ε used
  torch::Tensor iters;         // [B] int64
  torch::Tensor marginal_err;  // [B] L1 error of the returned plan's marginals
  torch::Tensor converged;     // [B] bool
};

SinkhornResult sinkhorn(const torch::Tensor& cost, const torch::Tensor& log_a, const torch::Tensor& log_b,
                        const SinkhornOptions& opt = {});

// "absolute" | "mean" | "max" (the config spelling) → EpsMode; throws on anything else.
EpsMode parse_eps_mode(const std::string& name);

// Uniform log-weights (−log n) of shape [B,n] on the device of `like`.
torch::Tensor uniform_log_weights(int64_t batch, int64_t n, const torch::Tensor& like);

// Problems that hit max_iter so far in this process (for run summaries).
int64_t sinkhorn_nonconverged_count();

}  // namespace otql
