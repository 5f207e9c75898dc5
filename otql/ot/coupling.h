// Couplings for conditional flow matching: how noise samples z_i are paired with targets a_j.
//
//   independent  I-CFM: z_i paired with a_i (random pairing)
//   ot           minibatch OT with uniform marginals (OT-CFM; with conditions, the augmented cost)
//   exact        the same cost solved exactly (Hungarian; needs m = n)
//   wcot         weighted conditional OT (OTQL paper, eqs. 3–7):
//                  p_j ∝ min(e^{λ A_j}, w_max)                        (eq. 5; A = −E, log space)
//                  c̄_i ~ Categorical(p) i.i.d.                         (eq. 4)
//                  C_ij = ‖z_i − a_j‖² + α²‖c̄_i − c_j‖²               (eq. 3, augmented vectors)
//                  Γ* = entropic OT(1/m, p; C, ε)                      (eq. 6)
//                  (i, j) ~ Γ*  m times with replacement               (eq. 7)
// `ot` is wcot with λ = 0: uniform p, the same augmented cost.
#pragma once

#include <torch/torch.h>

#include <string>

#include "otql/core/config.h"
#include "otql/ot/sinkhorn.h"

namespace otql {

struct CouplingConfig {
  std::string kind = "wcot";        // independent | ot | exact | wcot
  double lambda = 1.0;              // tilt λ
  double w_max = 100.0;             // weight clamp
  double alpha = 1.0;               // condition weight α in the augmented cost
  double eps = 0.05;                // entropic ε (relative to the mean cost unless eps_mode = absolute)
  std::string eps_mode = "mean";    // absolute | mean | max
  double tol = 1e-4;                // Sinkhorn L1 marginal tolerance
  int64_t max_iter = 500;
  int64_t check_every = 10;
  std::string pair_sampling = "flat";  // flat: m draws from the flattened plan; row: one j per noise row i
  // A plan whose L1 marginal error stays above this after max_iter is unusable (e.g. eps far
  // too small: the plan collapses onto a few targets): couple() stops with NumericalError.
  double max_marginal_error = 0.1;

  template <class V>
  void visit(V& v) {
    v("kind", kind, one_of({"independent", "ot", "exact", "wcot"}));
    v("lambda", lambda, at_least(0));
    v("w_max", w_max, positive());
    v("alpha", alpha, at_least(0));
    v("eps", eps, positive());
    v("eps_mode", eps_mode, one_of({"absolute", "mean", "max"}));
    v("tol", tol, positive());
    v("max_iter", max_iter, at_least(1));
    v("check_every", check_every, at_least(1));
    v("pair_sampling", pair_sampling, one_of({"flat", "row"}));
    v("max_marginal_error", max_marginal_error, positive());
  }
  SinkhornOptions sinkhorn_options() const;
};

// The Sinkhorn run of a plan still unusable after coupling.max_iter is repeated once with
// this many times the iterations before couple() gives up.
constexpr int kRetryIterations = 8;

struct CouplingBatch {
  torch::Tensor z;          // [m, d] source samples
  torch::Tensor a;          // [n, d] targets
  torch::Tensor c;          // [n, dc] target conditions, or undefined
  torch::Tensor advantage;  // [n] A_j = −E_j (wcot only; undefined = uniform)
};

struct CouplingResult {
  torch::Tensor z_idx, a_idx;  // [m] int64 pair indices
  torch::Tensor cbar;          // [m, dc] drawn source conditions (wcot/ot with conditions), else undefined
  torch::Tensor cbar_idx;      // [m] the rows they were drawn from (c̄_i = c[cbar_idx_i])
  torch::Tensor log_p;         // [n] normalized target log-weights
  double ess = 0;              // effective sample size of p, 1 / Σ p²
  double distinct_frac = 0;    // distinct targets drawn / n
  // Share of pairs whose source condition c̄_i was drawn from the target's own row (c̄_i = c_j
  // by index): how far the augmented cost keeps pairs within a state. -1 without conditions.
  // Even at α → ∞ it is at most Σ_j min(#{i: c̄_i = c_j}/m, p_j): c̄ is drawn with replacement,
  // so a state's share of sources and its target weight differ, and the plan's marginals
  // force the excess onto other states.
  double cond_match = -1;
  int64_t sinkhorn_iters = 0;
  double sinkhorn_err = 0;
  bool converged = true;
  bool retried = false;  // the first Sinkhorn run missed max_marginal_error; solved again, longer
};

// log p_j = min(λ A_j, log w_max) − logsumexp(·): never overflows, whatever λA is.
torch::Tensor tilted_log_weights(const torch::Tensor& advantage, double lambda, double w_max);

// Squared Euclidean cost matrix ‖x_i − y_j‖², [m, n], clamped at 0.
torch::Tensor squared_distances(const torch::Tensor& x, const torch::Tensor& y);

// The augmented cost of eq. 3, C_ij = ‖z_i − a_j‖² + α²‖c̄_i − c_j‖² ([m, n]; without c̄/c or at
// α = 0 only the first term), equal bit for bit to squared_distances(z, a) + α² ·
// squared_distances(c̄, c); on the CPU in one fused pass. NaN/Inf → NumericalError.
torch::Tensor augmented_cost(const torch::Tensor& z, const torch::Tensor& a, const torch::Tensor& cbar,
                             const torch::Tensor& c, double alpha);

CouplingResult couple(const CouplingConfig& cfg, const CouplingBatch& batch);

}  // namespace otql
