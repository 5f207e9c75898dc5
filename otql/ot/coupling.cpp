#include "otql/ot/coupling.h"

#include <cmath>
#include <stdexcept>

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

torch::Tensor draw_pairs_flat(const torch::Tensor& plan, int64_t m) {
  return torch::multinomial(plan.reshape({-1}), m, /*replacement=*/true);
}

void fill_diagnostics(CouplingResult& r, int64_t n) {
  auto p = r.log_p.exp();
  r.ess = 1.0 / (p * p).sum().item<double>();
  r.distinct_frac = double(std::get<0>(at::_unique(r.a_idx)).numel()) / double(n);
}

}  // namespace

CouplingResult couple(const CouplingConfig& cfg, const CouplingBatch& batch) {
  torch::NoGradGuard no_grad;  // the coupling picks pairs; gradients flow only through the loss
  const auto& z = batch.z;
  const auto& a = batch.a;
  TORCH_CHECK(z.dim() == 2 && a.dim() == 2 && z.size(1) == a.size(1), "couple: z [m,d] and a [n,d] expected");
  const int64_t m = z.size(0), n = a.size(0);
  const bool has_c = batch.c.defined() && batch.c.numel() > 0;
  auto lopt = torch::TensorOptions().dtype(torch::kLong).device(z.device());
  CouplingResult r;

  const bool tilted = cfg.kind == "wcot" && batch.advantage.defined();
  r.log_p = tilted ? tilted_log_weights(batch.advantage.to(torch::kFloat), cfg.lambda, cfg.w_max)
                   : torch::full({n}, -std::log(double(n)), z.options().dtype(torch::kFloat));

  if (cfg.kind == "independent") {
    r.z_idx = torch::arange(m, lopt);
    r.a_idx = m == n ? torch::arange(n, lopt) : torch::randint(n, {m}, lopt);
    fill_diagnostics(r, n);
    return r;
  }

  // Eqs. 3–4: augmented cost with source conditions drawn from Categorical(p).
  auto cost = squared_distances(z, a);
  if (has_c && cfg.alpha > 0) {
    auto cidx = torch::multinomial(r.log_p.exp(), m, /*replacement=*/true);
    r.cbar = batch.c.index_select(0, cidx);
    cost = cost + (cfg.alpha * cfg.alpha) * squared_distances(r.cbar, batch.c);
  }

  if (cfg.kind == "exact") {
    if (m != n) throw std::invalid_argument("coupling.kind=exact needs as many noise samples as targets");
    r.z_idx = torch::arange(m, lopt);
    r.a_idx = exact_assignment(cost.unsqueeze(0)).squeeze(0).to(z.device());
    fill_diagnostics(r, n);
    return r;
  }

  // Eq. 6: entropic OT between uniform noise weights and p.
  auto log_a = torch::full({1, m}, -std::log(double(m)), cost.options());
  auto sk = sinkhorn(cost.unsqueeze(0), log_a, r.log_p.to(cost.dtype()).unsqueeze(0), cfg.sinkhorn_options());
  auto plan = sk.plan.squeeze(0);
  r.sinkhorn_iters = sk.iters.item<int64_t>();
  r.sinkhorn_err = sk.marginal_err.item<double>();
  r.converged = sk.converged.item<bool>();

  // Eq. 7: draw m pairs from Γ*.
  if (cfg.pair_sampling == "row") {
    r.z_idx = torch::arange(m, lopt);
    r.a_idx = torch::multinomial(plan, 1, /*replacement=*/true).squeeze(1);
  } else {
    auto flat = draw_pairs_flat(plan, m);
    r.z_idx = torch::div(flat, n, "floor");
    r.a_idx = torch::remainder(flat, n);
  }
  fill_diagnostics(r, n);
  return r;
}

}  // namespace otql
