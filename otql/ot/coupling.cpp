#include "otql/ot/coupling.h"

#include <cmath>
#include <optional>
#include <stdexcept>

#include "otql/core/errors.h"
#include "otql/core/machine.h"
#include "otql/core/tensor_trace.h"
#include "otql/ot/exact_ot.h"

namespace otql {

SinkhornOptions CouplingConfig::sinkhorn_options() const {
  SinkhornOptions o;
  o.eps = eps;
  o.eps_mode = parse_eps_mode(eps_mode);
  o.tol = tol;
  o.max_iter = int(max_iter);
  o.check_every = int(check_every);
  return o;
}

torch::Tensor tilted_log_weights(const torch::Tensor& advantage, double lambda, double w_max) {
  auto logits = torch::clamp_max(lambda * advantage, std::log(w_max));
  return logits - torch::logsumexp(logits, 0);
}

torch::Tensor squared_distances(const torch::Tensor& x, const torch::Tensor& y) {
  auto xx = (x * x).sum(1, true);
  auto yy = (y * y).sum(1, true).t();
  return torch::clamp_min(xx + yy - 2 * torch::mm(x, y.t()), 0);
}

namespace {

// NaN/Inf in what the coupling reads (advantages, costs, plans) stops the run with the
// numeric-error message (exit 3) instead of reaching torch::multinomial, which would throw a
// generic error or, for some inputs, draw from garbage.
void require_finite(const torch::Tensor& t, const char* what) {
  if (!torch::isfinite(t).all().item<bool>())
    throw NumericalError(std::string("coupling: ") + what + " has NaN/Inf values");
}

// Weights for torch::multinomial: finite, non-negative, positive mass (each row for 2-D).
void require_distribution(const torch::Tensor& w, const char* what) {
  if (w.dim() == 1 && w.is_cpu() && w.scalar_type() == torch::kFloat && w.is_contiguous()) {
    // One pass instead of five LibTorch reductions (the flattened plan is m·n long).
    const float* p = w.data_ptr<float>();
    bool finite = true, negative = false;
    double mass = 0;
    for (int64_t i = 0, len = w.numel(); i < len; ++i) {
      finite &= std::isfinite(p[i]);
      negative |= p[i] < 0.f;
      mass += p[i];
    }
    if (!finite) throw NumericalError(std::string("coupling: ") + what + " has NaN/Inf values");
    if (negative || !(mass > 0))
      throw NumericalError(std::string("coupling: ") + what + " is not a distribution (negative or zero mass)");
    return;
  }
  require_finite(w, what);
  const auto mass = w.dim() == 2 ? w.sum(1) : w.sum().reshape({1});
  if ((w < 0).any().item<bool>() || !(mass > 0).all().item<bool>())
    throw NumericalError(std::string("coupling: ") + what + " is not a distribution (negative or zero mass)");
}

torch::Tensor draw_pairs_flat(const torch::Tensor& plan, int64_t m) {
  const auto flat = plan.reshape({-1});
  require_distribution(flat, "the transport plan");
  return torch::multinomial(flat, m, /*replacement=*/true);
}

// Also the pairs' record point for side-by-side checks (otql/core/tensor_trace.h): every
// coupling kind ends here.
void fill_diagnostics(CouplingResult& r, int64_t n, const torch::Tensor& cidx = {}) {
  if (cidx.defined()) r.cond_match = cidx.index_select(0, r.z_idx).eq(r.a_idx).to(torch::kFloat).mean().item<double>();
  TensorTrace::record("coupling.z_idx", r.z_idx);
  TensorTrace::record("coupling.a_idx", r.a_idx);
  auto p = r.log_p.exp();
  r.ess = 1.0 / (p * p).sum().item<double>();
  r.distinct_frac = double(std::get<0>(at::_unique(r.a_idx)).numel()) / double(n);
}

}  // namespace

torch::Tensor augmented_cost(const torch::Tensor& z, const torch::Tensor& a, const torch::Tensor& cbar,
                             const torch::Tensor& c, double alpha) {
  const bool has_c = cbar.defined() && c.defined() && alpha > 0;
  const auto fused = [](const torch::Tensor& t) { return t.is_cpu() && t.scalar_type() == torch::kFloat; };
  if (!fused(z) || !fused(a) || (has_c && (!fused(cbar) || !fused(c)))) {
    auto cost = squared_distances(z, a);
    if (has_c) cost = cost + (alpha * alpha) * squared_distances(cbar, c);
    require_finite(cost, "the cost matrix");
    return cost;
  }
  // The same float operations, in the same order, as the LibTorch expression above: the
  // row norms and the cross products from the same calls, then per entry
  // max((xx_i + yy_j) − 2 g_ij, 0) [+ float(α²) · max((cc_i + cd_j) − 2 h_ij, 0)]. Built for
  // baseline x86-64 (no FMA to contract the last multiply-add into), so the result is equal
  // bit for bit (tests/ot/test_ot.cpp), in one pass over m × n instead of ten.
  const int64_t m = z.size(0), n = a.size(0);
  const auto xx = (z * z).sum(1).contiguous(), yy = (a * a).sum(1).contiguous();
  const auto g = torch::mm(z, a.t()).contiguous();
  torch::Tensor cc, cd, h;
  if (has_c) cc = (cbar * cbar).sum(1).contiguous(), cd = (c * c).sum(1).contiguous(), h = torch::mm(cbar, c.t()).contiguous();
  auto cost = torch::empty({m, n}, z.options());
  const float *px = xx.data_ptr<float>(), *py = yy.data_ptr<float>(), *pg = g.data_ptr<float>();
  const float *pc = has_c ? cc.data_ptr<float>() : nullptr, *pd = has_c ? cd.data_ptr<float>() : nullptr;
  const float* ph = has_c ? h.data_ptr<float>() : nullptr;
  const float s = float(alpha * alpha);
  float* out = cost.data_ptr<float>();
  double total = 0;  // NaN/Inf anywhere makes it non-finite (a double cannot overflow here)
  for (int64_t i = 0; i < m; ++i) {
    const float* gi = pg + i * n;
    float* oi = out + i * n;
    for (int64_t j = 0; j < n; ++j) {
      const float d = (px[i] + py[j]) - 2.f * gi[j];
      oi[j] = d < 0.f ? 0.f : d;
    }
    if (has_c) {
      const float* hi = ph + i * n;
      for (int64_t j = 0; j < n; ++j) {
        const float e = (pc[i] + pd[j]) - 2.f * hi[j];
        const float t = s * (e < 0.f ? 0.f : e);
        oi[j] = oi[j] + t;
      }
    }
    for (int64_t j = 0; j < n; ++j) total += double(oi[j]);
  }
  if (!std::isfinite(total)) throw NumericalError("coupling: the cost matrix has NaN/Inf values");
  return cost;
}

CouplingResult couple(const CouplingConfig& cfg, const CouplingBatch& batch) {
  torch::NoGradGuard no_grad;  // the coupling picks pairs; gradients flow only through the loss
  const auto& z = batch.z;
  const auto& a = batch.a;
  TORCH_CHECK(z.dim() == 2 && a.dim() == 2 && z.size(1) == a.size(1), "couple: z [m,d] and a [n,d] expected");
  const int64_t m = z.size(0), n = a.size(0);
  // A batch's coupling is many small ops on m × n (cost, checks, sampling): on the CPU up to
  // 1024 × 1024 one thread is faster than two threads' fork/join per op.
  std::optional<SerialThreads> serial;
  if (z.is_cpu() && m * n <= (int64_t(1) << 20)) serial.emplace();
  const bool has_c = batch.c.defined() && batch.c.numel() > 0;
  auto lopt = torch::TensorOptions().dtype(torch::kLong).device(z.device());
  CouplingResult r;

  const bool tilted = cfg.kind == "wcot" && batch.advantage.defined();
  if (tilted) require_finite(batch.advantage, "the advantages A_j");
  r.log_p = tilted ? tilted_log_weights(batch.advantage.to(torch::kFloat), cfg.lambda, cfg.w_max)
                   : torch::full({n}, -std::log(double(n)), z.options().dtype(torch::kFloat));

  if (cfg.kind == "independent") {
    r.z_idx = torch::arange(m, lopt);
    r.a_idx = m == n ? torch::arange(n, lopt) : torch::randint(n, {m}, lopt);
    fill_diagnostics(r, n);
    return r;
  }

  // Eqs. 3–4: augmented cost with source conditions drawn from Categorical(p).
  torch::Tensor cidx;  // source row i's condition is c[cidx_i]
  if (has_c && cfg.alpha > 0) {
    const auto p = r.log_p.exp();
    require_distribution(p, "the target weights p");
    cidx = torch::multinomial(p, m, /*replacement=*/true);
    TensorTrace::record("coupling.cbar_idx", cidx);
    r.cbar_idx = cidx;
    r.cbar = batch.c.index_select(0, cidx);
  }
  auto cost = augmented_cost(z, a, r.cbar, batch.c, cidx.defined() ? cfg.alpha : 0.0);

  if (cfg.kind == "exact") {
    if (m != n) throw std::invalid_argument("coupling.kind=exact needs as many noise samples as targets");
    r.z_idx = torch::arange(m, lopt);
    r.a_idx = exact_assignment(cost.unsqueeze(0)).squeeze(0).to(z.device());
    fill_diagnostics(r, n, cidx);
    return r;
  }

  // Eq. 6: entropic OT between uniform noise weights and p.
  auto log_a = torch::full({1, m}, -std::log(double(m)), cost.options());
  auto sk = sinkhorn(cost.unsqueeze(0), log_a, r.log_p.to(cost.dtype()).unsqueeze(0), cfg.sinkhorn_options());
  // A plan still far off after max_iter gets one more try, kRetryIterations × max_iter long,
  // before it is declared unusable.
  // The retry runs the log-domain solver (the tensor-op reference) in double precision: the
  // float kernel solver can stall at a fixed point with far-off marginals (seen at 0.13 after
  // 500 and after 4000 iterations on one open-microwave batch).
  if (!sk.converged.item<bool>() && !(sk.marginal_err.item<double>() <= cfg.max_marginal_error)) {
    auto longer = cfg.sinkhorn_options();
    longer.max_iter *= kRetryIterations;
    longer.force_generic = true;
    auto sk64 = sinkhorn(cost.unsqueeze(0).to(torch::kDouble), log_a.to(torch::kDouble),
                         r.log_p.to(torch::kDouble).unsqueeze(0), longer);
    sk.plan = sk64.plan.to(cost.dtype());
    sk.iters = sk64.iters, sk.marginal_err = sk64.marginal_err, sk.converged = sk64.converged;
    r.retried = true;
  }
  auto plan = sk.plan.squeeze(0);
  TensorTrace::record("coupling.plan", plan);
  r.sinkhorn_iters = sk.iters.item<int64_t>();
  r.sinkhorn_err = sk.marginal_err.item<double>();
  r.converged = sk.converged.item<bool>();
  // A plan that missed the tolerance by a little is still a good coupling (the warning in
  // sinkhorn counts those); one whose marginals are far off is not.
  if (!r.converged && !(r.sinkhorn_err <= cfg.max_marginal_error))
    throw NumericalError("coupling: entropic OT did not converge: L1 marginal error " + std::to_string(r.sinkhorn_err) +
                         " after " + std::to_string(r.sinkhorn_iters) + " iterations (a log-domain retry at " +
                         std::to_string(kRetryIterations) + "x coupling.max_iter included) is above coupling.max_marginal_error " +
                         std::to_string(cfg.max_marginal_error) + "; the plan is unusable (coupling.eps " +
                         std::to_string(cfg.eps) + " is probably far too small: raise it, or coupling.max_iter)");

  // Eq. 7: draw m pairs from Γ*.
  if (cfg.pair_sampling == "row") {
    r.z_idx = torch::arange(m, lopt);
    require_distribution(plan, "the transport plan");
    r.a_idx = torch::multinomial(plan, 1, /*replacement=*/true).squeeze(1);
  } else {
    auto flat = draw_pairs_flat(plan, m);
    r.z_idx = torch::div(flat, n, "floor");
    r.a_idx = torch::remainder(flat, n);
  }
  fill_diagnostics(r, n, cidx);
  return r;
}

}  // namespace otql
