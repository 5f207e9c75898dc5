#include "otql/sinkhorn.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <vector>

#include "otql/fast_math.h"

// Hot kernels are compiled for AVX-512, AVX2+FMA and baseline x86-64 and picked at load time,
// so one binary is fast here and still runs on any x86-64 machine (and builds elsewhere).
#if defined(__x86_64__) && defined(__GNUC__) && !defined(__clang__)
#define OTQL_MULTIVERSION __attribute__((target_clones("arch=x86-64-v4", "arch=x86-64-v3", "default")))
#else
#define OTQL_MULTIVERSION
#endif

namespace otql {

namespace {

std::atomic<int64_t> g_nonconverged{0};
std::once_flag g_warn_once;

void report_nonconverged(int64_t count, int max_iter, double err) {
  g_nonconverged += count;
  std::call_once(g_warn_once, [&] {
    spdlog::warn("sinkhorn: {} problem(s) did not reach the tolerance in {} iterations (L1 marginal error {:.2e}); "
                 "returning the best plan. Further cases are counted, not warned.",
                 count, max_iter, err);
  });
}

constexpr float kNegInf = -std::numeric_limits<float>::infinity();
// Scalings outside this range are absorbed into the log potentials before they lose precision.
constexpr float kAbsorbHi = 1e15f, kAbsorbLo = 1e-15f;

double resolve_eps(double eps_opt, EpsMode mode, const float* C, int64_t count) {
  if (mode == EpsMode::Absolute) return eps_opt;
  double acc = 0;
  for (int64_t k = 0; k < count; ++k) acc = mode == EpsMode::RelativeMean ? acc + C[k] : std::max(acc, double(C[k]));
  const double scale = mode == EpsMode::RelativeMean ? acc / double(count) : acc;
  // A zero cost matrix makes every plan optimal; any positive ε then gives the product plan.
  return scale > 0 ? eps_opt * scale : 1.0;
}

// ---- kernels (raw loops, vectorized) ---------------------------------------------------------

// K_ij = exp(F_i + G_j − S_ij)
OTQL_MULTIVERSION void rebuild_kernel(float* K, const float* S, const float* F, const float* G, int n, int m) {
  for (int i = 0; i < n; ++i) {
    const float fi = F[i];
    float* Ki = K + int64_t(i) * m;
    const float* Si = S + int64_t(i) * m;
#pragma omp simd
    for (int j = 0; j < m; ++j) Ki[j] = fm::exp(fi + G[j] - Si[j]);
  }
}

OTQL_MULTIVERSION void scale_copy(float* dst, const float* src, float s, int64_t count) {
#pragma omp simd
  for (int64_t k = 0; k < count; ++k) dst[k] = src[k] * s;
}

// Log-domain row update F_i = log a_i − LSE_j(G_j − S_ij); `tmp` holds m floats.
OTQL_MULTIVERSION void logdomain_rows(float* F, const float* S, const float* G, const float* log_a, int n, int m,
                                      float* tmp) {
  for (int i = 0; i < n; ++i) {
    const float* Si = S + int64_t(i) * m;
    float mx = kNegInf;
    for (int j = 0; j < m; ++j) mx = std::max(mx, G[j] - Si[j]);
    float s = 0;
#pragma omp simd reduction(+ : s)
    for (int j = 0; j < m; ++j) s += fm::exp(G[j] - Si[j] - mx);
    F[i] = log_a[i] - (mx + std::log(s));
  }
  (void)tmp;
}

// Log-domain column update G_j = log b_j − LSE_i(F_i − S_ij); `mx`, `acc` hold m floats.
OTQL_MULTIVERSION void logdomain_cols(float* G, const float* S, const float* F, const float* log_b, int n, int m,
                                      float* mx, float* acc) {
  for (int j = 0; j < m; ++j) mx[j] = kNegInf, acc[j] = 0;
  for (int i = 0; i < n; ++i) {
    const float* Si = S + int64_t(i) * m;
#pragma omp simd
    for (int j = 0; j < m; ++j) mx[j] = std::max(mx[j], F[i] - Si[j]);
  }
  for (int i = 0; i < n; ++i) {
    const float* Si = S + int64_t(i) * m;
#pragma omp simd
    for (int j = 0; j < m; ++j) acc[j] += fm::exp(F[i] - Si[j] - mx[j]);
  }
  for (int j = 0; j < m; ++j) G[j] = log_b[j] - (mx[j] + std::log(acc[j]));
}

// One fused Sinkhorn iteration over K: u_i = a_i / (K v)_i, then w = Kᵀ u while row i is hot.
// Returns false if a row sum under- or overflowed (the caller then stabilizes in log domain).
OTQL_MULTIVERSION bool fused_row_pass(const float* K, const float* a, const float* v, float* u, float* w, int n,
                                      int m) {
  for (int j = 0; j < m; ++j) w[j] = 0;
  bool ok = true;
  for (int i = 0; i < n; ++i) {
    const float* Ki = K + int64_t(i) * m;
    float d = 0;
#pragma omp simd reduction(+ : d)
    for (int j = 0; j < m; ++j) d += Ki[j] * v[j];
    const float ui = a[i] / d;
    ok &= (d > 0) & (ui <= std::numeric_limits<float>::max());
    u[i] = ui;
#pragma omp simd
    for (int j = 0; j < m; ++j) w[j] += ui * Ki[j];
  }
  return ok;
}

// Row initialisation: K_ij = a_i exp(min_j S_ij − S_ij) / Σ_j(...), F_i accordingly.
OTQL_MULTIVERSION void init_rows(float* K, const float* S, float* F, const float* a, const float* log_a, int n, int m) {
  for (int i = 0; i < n; ++i) {
    const float* Si = S + int64_t(i) * m;
    float* Ki = K + int64_t(i) * m;
    float mn = Si[0];
#pragma omp simd reduction(min : mn)
    for (int j = 0; j < m; ++j) mn = std::min(mn, Si[j]);
    float s = 0;
#pragma omp simd reduction(+ : s)
    for (int j = 0; j < m; ++j) {
      Ki[j] = fm::exp(mn - Si[j]);
      s += Ki[j];
    }
    const float scale = a[i] / s;
#pragma omp simd
    for (int j = 0; j < m; ++j) Ki[j] *= scale;
    F[i] = log_a[i] + mn - std::log(s);
  }
}

// w_j = Σ_i K_ij
OTQL_MULTIVERSION void column_sums(const float* K, float* w, int n, int m) {
  for (int j = 0; j < m; ++j) w[j] = 0;
  for (int i = 0; i < n; ++i) {
    const float* Ki = K + int64_t(i) * m;
#pragma omp simd
    for (int j = 0; j < m; ++j) w[j] += Ki[j];
  }
}

// K_ij *= u_i v_j (the final plan), returning the L1 row error; `w` receives column sums.
OTQL_MULTIVERSION float scale_plan(float* K, const float* u, const float* v, const float* a, float* w, int n, int m) {
  for (int j = 0; j < m; ++j) w[j] = 0;
  float row_err = 0;
  for (int i = 0; i < n; ++i) {
    float* Ki = K + int64_t(i) * m;
    const float ui = u[i];
    float s = 0;
#pragma omp simd reduction(+ : s)
    for (int j = 0; j < m; ++j) {
      Ki[j] *= ui * v[j];
      s += Ki[j];
      w[j] += Ki[j];
    }
    row_err += std::fabs(s - a[i]);
  }
  return row_err;
}

// One problem, compacted to its positive-weight rows and columns.
struct Problem {
  int n = 0, m = 0;
  std::vector<float> S, K;              // scaled cost C/ε and kernel, n×m
  std::vector<float> log_a, log_b, a, b;
  std::vector<float> F, G, u, v, w;     // absorbed log potentials (units of ε) and scalings
  std::vector<float> bestF, bestG, tmp1, tmp2;

  void resize(int n_, int m_) {
    n = n_, m = m_;
    S.resize(size_t(n) * m), K.resize(size_t(n) * m);
    for (auto* x : {&log_a, &a, &F, &u, &bestF}) x->assign(n, 0.f);
    for (auto* x : {&log_b, &b, &G, &v, &w, &bestG, &tmp1, &tmp2}) x->assign(m, 0.f);
  }

  void absorb_scalings() {
    for (int i = 0; i < n; ++i) F[i] += std::log(u[i]), u[i] = 1;
    for (int j = 0; j < m; ++j) G[j] += std::log(v[j]), v[j] = 1;
    rebuild_kernel(K.data(), S.data(), F.data(), G.data(), n, m);
  }

  // Exact log-domain half-steps from the current potentials, then a fresh kernel.
  void stabilize_log_domain() {
    logdomain_rows(F.data(), S.data(), G.data(), log_a.data(), n, m, tmp1.data());
    logdomain_cols(G.data(), S.data(), F.data(), log_b.data(), n, m, tmp1.data(), tmp2.data());
    rebuild_kernel(K.data(), S.data(), F.data(), G.data(), n, m);
    std::fill(u.begin(), u.end(), 1.f);
    std::fill(v.begin(), v.end(), 1.f);
  }

  // Start: G = 0 and F from an exact row update, computed with one exp pass (K = a_i E_ij / Σ_j E_ij).
  void initialize() {
    std::fill(G.begin(), G.end(), 0.f);
    std::fill(u.begin(), u.end(), 1.f);
    init_rows(K.data(), S.data(), F.data(), a.data(), log_a.data(), n, m);
    // First column update in kernel domain if no column underflowed, else in log domain.
    column_sums(K.data(), w.data(), n, m);
    bool ok = true;
    for (int j = 0; j < m; ++j) ok &= std::isnormal(w[j]);
    if (ok) {
      for (int j = 0; j < m; ++j) v[j] = b[j] / w[j];
    } else {
      stabilize_log_domain();
    }
  }

  struct Outcome {
    int iters = 0;
    bool converged = false;
    float err = 0;
    bool from_best = false;  // plan rebuilt from the best snapshot
  };

  Outcome solve(double tol, int check_every, int max_iter, bool l2_norm) {
    initialize();
    Outcome out;
    float best_err = std::numeric_limits<float>::infinity();
    bool have_best = false;
    for (int it = 1; it <= max_iter; ++it) {
      out.iters = it;
      if (!fused_row_pass(K.data(), a.data(), v.data(), u.data(), w.data(), n, m)) {
        stabilize_log_domain();
        continue;
      }
      if (it % check_every == 0 || it == max_iter) {
        float err = 0;
        if (l2_norm) {
          for (int j = 0; j < m; ++j) err += (v[j] * w[j] - b[j]) * (v[j] * w[j] - b[j]);
          err = std::sqrt(err);
        } else {
          for (int j = 0; j < m; ++j) err += std::fabs(v[j] * w[j] - b[j]);
        }
        if (std::isfinite(err) && err < best_err) {
          best_err = err, have_best = true;
          for (int i = 0; i < n; ++i) bestF[i] = F[i] + std::log(u[i]);
          for (int j = 0; j < m; ++j) bestG[j] = G[j] + std::log(v[j]);
        }
        if (err <= tol) {
          out.converged = true;
          out.err = err;
          break;  // keep v: (u, v) has exact rows and columns within tol
        }
      }
      float vmin = std::numeric_limits<float>::max(), vmax = 0, umin = vmin, umax = 0;
      for (int j = 0; j < m; ++j) {
        v[j] = b[j] / w[j];
        vmin = std::min(vmin, v[j]), vmax = std::max(vmax, v[j]);
      }
      for (int i = 0; i < n; ++i) umin = std::min(umin, u[i]), umax = std::max(umax, u[i]);
      const bool finite = std::isfinite(vmax) && vmin > 0;
      if (!finite) {
        stabilize_log_domain();
      } else if (vmax > kAbsorbHi || vmin < kAbsorbLo || umax > kAbsorbHi || umin < kAbsorbLo) {
        absorb_scalings();
      }
    }
    if (out.converged) {
      for (int i = 0; i < n; ++i) F[i] += std::log(u[i]);
      for (int j = 0; j < m; ++j) G[j] += std::log(v[j]);
    } else {
      if (have_best) F = bestF, G = bestG;
      else stabilize_log_domain();  // never had a finite error: one exact pass
      rebuild_kernel(K.data(), S.data(), F.data(), G.data(), n, m);
      std::fill(u.begin(), u.end(), 1.f);
      std::fill(v.begin(), v.end(), 1.f);
      out.from_best = true;
    }
    // The returned plan and its own L1 error (worse of the two marginals).
    const float row_err = scale_plan(K.data(), u.data(), v.data(), a.data(), tmp1.data(), n, m);
    float col_err = 0;
    for (int j = 0; j < m; ++j) col_err += std::fabs(tmp1[j] - b[j]);
    out.err = std::max(row_err, col_err);
    return out;
  }
};

// Normalized weights of the positive entries; returns their indices.
std::vector<int> active_weights(const float* logw, int len, std::vector<float>& log_norm, const char* side) {
  std::vector<int> idx;
  float mx = kNegInf;
  for (int k = 0; k < len; ++k) {
    if (std::isnan(logw[k]) || logw[k] == std::numeric_limits<float>::infinity())
      throw std::invalid_argument(std::string("sinkhorn: ") + side + " log-weights contain NaN or +inf");
    if (logw[k] > kNegInf) idx.push_back(k), mx = std::max(mx, logw[k]);
  }
  if (idx.empty()) throw std::invalid_argument(std::string("sinkhorn: all ") + side + " weights are zero");
  double s = 0;
  for (int k : idx) s += std::exp(double(logw[k] - mx));
  const float lse = mx + float(std::log(s));
  log_norm.clear();
  for (int k : idx) log_norm.push_back(logw[k] - lse);
  return idx;
}

void check_inputs(const torch::Tensor& C, const torch::Tensor& la, const torch::Tensor& lb) {
  TORCH_CHECK(C.dim() == 3, "sinkhorn: cost must be [B,n,m], got ", C.sizes());
  TORCH_CHECK(la.dim() == 2 && la.size(0) == C.size(0) && la.size(1) == C.size(1),
              "sinkhorn: log_a must be [B,n] = ", C.size(0), "x", C.size(1), ", got ", la.sizes());
  TORCH_CHECK(lb.dim() == 2 && lb.size(0) == C.size(0) && lb.size(1) == C.size(2),
              "sinkhorn: log_b must be [B,m] = ", C.size(0), "x", C.size(2), ", got ", lb.sizes());
  TORCH_CHECK(C.size(1) > 0 && C.size(2) > 0, "sinkhorn: empty problem");
  if (!torch::isfinite(C).all().item<bool>())
    throw std::invalid_argument("sinkhorn: cost matrix contains NaN or Inf");
}

// ---- CPU solver ------------------------------------------------------------------------------
SinkhornResult sinkhorn_cpu(const torch::Tensor& cost, const torch::Tensor& log_a, const torch::Tensor& log_b,
                            const SinkhornOptions& opt) {
  const auto C = cost.to(torch::kFloat).contiguous();
  const auto LA = log_a.to(torch::kFloat).contiguous();
  const auto LB = log_b.to(torch::kFloat).contiguous();
  const int64_t B = C.size(0);
  const int n = int(C.size(1)), m = int(C.size(2));
  auto fopt = torch::TensorOptions().dtype(torch::kFloat);
  auto plan = torch::empty({B, n, m}, fopt);
  auto f = torch::empty({B, n}, fopt), g = torch::empty({B, m}, fopt);
  auto eps_t = torch::empty({B}, torch::TensorOptions().dtype(torch::kDouble));
  auto iters = torch::empty({B}, torch::TensorOptions().dtype(torch::kLong));
  auto err_t = torch::empty({B}, fopt);
  auto conv = torch::empty({B}, torch::TensorOptions().dtype(torch::kBool));
  std::atomic<int64_t> failed{0};
  std::atomic<float> worst_err{0};
  std::vector<std::string> errors(B);

  at::parallel_for(0, B, 1, [&](int64_t b0, int64_t b1) {
    Problem p;
    std::vector<float> la_n, lb_n;
    for (int64_t bi = b0; bi < b1; ++bi) {
      try {
        const float* Cb = C.data_ptr<float>() + bi * int64_t(n) * m;
        const auto rows = active_weights(LA.data_ptr<float>() + bi * n, n, la_n, "source");
        const auto cols = active_weights(LB.data_ptr<float>() + bi * m, m, lb_n, "target");
        const double eps = resolve_eps(opt.eps, opt.eps_mode, Cb, int64_t(n) * m);
        if (!(eps > 0) || !std::isfinite(eps)) throw std::invalid_argument("sinkhorn: eps must be positive and finite");
        const float inv = float(1.0 / eps);
        const int nr = int(rows.size()), mc = int(cols.size());
        p.resize(nr, mc);
        const bool dense = nr == n && mc == m;  // all weights positive: no gather/scatter
        for (int r = 0; r < nr; ++r) p.log_a[r] = la_n[r], p.a[r] = std::exp(la_n[r]);
        if (dense) {
          scale_copy(p.S.data(), Cb, inv, int64_t(n) * m);
        } else {
          for (int r = 0; r < nr; ++r) {
            const float* Crow = Cb + int64_t(rows[r]) * m;
            float* Srow = p.S.data() + int64_t(r) * mc;
            for (int c = 0; c < mc; ++c) Srow[c] = Crow[cols[c]] * inv;
          }
        }
        for (int c = 0; c < mc; ++c) p.log_b[c] = lb_n[c], p.b[c] = std::exp(lb_n[c]);
        const auto res = p.solve(opt.tol, std::max(1, opt.check_every), std::max(1, opt.max_iter),
                                 opt.stop_norm == StopNorm::L2);

        // Scatter back to full size; zero-weight points get the soft c-transform potential.
        float* P = plan.data_ptr<float>() + bi * int64_t(n) * m;
        float* fb = f.data_ptr<float>() + bi * n;
        float* gb = g.data_ptr<float>() + bi * m;
        if (opt.log_plan) {
          std::fill(P, P + int64_t(n) * m, kNegInf);
          for (int r = 0; r < nr; ++r)
            for (int c = 0; c < mc; ++c)
              P[int64_t(rows[r]) * m + cols[c]] = p.F[r] + p.G[c] - p.S[int64_t(r) * mc + c];
        } else if (dense) {
          std::copy(p.K.begin(), p.K.end(), P);
        } else {
          std::fill(P, P + int64_t(n) * m, 0.f);
          for (int r = 0; r < nr; ++r)
            for (int c = 0; c < mc; ++c) P[int64_t(rows[r]) * m + cols[c]] = p.K[int64_t(r) * mc + c];
        }
        std::vector<char> row_on(n, 0), col_on(m, 0);
        for (int r = 0; r < nr; ++r) fb[rows[r]] = float(eps) * p.F[r], row_on[rows[r]] = 1;
        for (int c = 0; c < mc; ++c) gb[cols[c]] = float(eps) * p.G[c], col_on[cols[c]] = 1;
        for (int i = 0; i < n; ++i) {
          if (row_on[i]) continue;
          double mx = -1e300, s = 0;
          for (int c = 0; c < mc; ++c) mx = std::max(mx, double(p.G[c]) - Cb[int64_t(i) * m + cols[c]] * inv);
          for (int c = 0; c < mc; ++c) s += std::exp(double(p.G[c]) - Cb[int64_t(i) * m + cols[c]] * inv - mx);
          fb[i] = float(-eps * (mx + std::log(s)));
        }
        for (int j = 0; j < m; ++j) {
          if (col_on[j]) continue;
          double mx = -1e300, s = 0;
          for (int r = 0; r < nr; ++r) mx = std::max(mx, double(p.F[r]) - Cb[int64_t(rows[r]) * m + j] * inv);
          for (int r = 0; r < nr; ++r) s += std::exp(double(p.F[r]) - Cb[int64_t(rows[r]) * m + j] * inv - mx);
          gb[j] = float(-eps * (mx + std::log(s)));
        }
        eps_t.data_ptr<double>()[bi] = eps;
        iters.data_ptr<int64_t>()[bi] = res.iters;
        err_t.data_ptr<float>()[bi] = res.err;
        conv.data_ptr<bool>()[bi] = res.converged;
        if (!res.converged) {
          ++failed;
          float w = worst_err.load();
          while (res.err > w && !worst_err.compare_exchange_weak(w, res.err)) {
          }
        }
      } catch (const std::exception& e) {
        errors[bi] = e.what();
      }
    }
  });
  for (int64_t bi = 0; bi < B; ++bi)
    if (!errors[bi].empty()) throw std::invalid_argument(errors[bi] + " (problem " + std::to_string(bi) + ")");
  if (failed > 0) report_nonconverged(failed, opt.max_iter, worst_err.load());
  const auto dt = cost.scalar_type();
  return {plan.to(dt), f.to(dt), g.to(dt), eps_t, iters, err_t, conv};
}

// ---- generic (any device) log-domain solver --------------------------------------------------
SinkhornResult sinkhorn_generic(const torch::Tensor& cost, const torch::Tensor& log_a, const torch::Tensor& log_b,
                                const SinkhornOptions& opt) {
  const int64_t B = cost.size(0);
  if (!torch::isfinite(log_a.masked_fill(log_a == -INFINITY, 0)).all().item<bool>() ||
      !torch::isfinite(log_b.masked_fill(log_b == -INFINITY, 0)).all().item<bool>())
    throw std::invalid_argument("sinkhorn: log-weights contain NaN or +inf");
  if ((log_a.amax(1) == -INFINITY).any().item<bool>() || (log_b.amax(1) == -INFINITY).any().item<bool>())
    throw std::invalid_argument("sinkhorn: all weights of a problem are zero");
  const auto la = log_a - torch::logsumexp(log_a, 1, true);
  const auto lb = log_b - torch::logsumexp(log_b, 1, true);
  torch::Tensor eps;
  if (opt.eps_mode == EpsMode::Absolute) {
    eps = torch::full({B}, opt.eps, cost.options());
  } else {
    auto scale = opt.eps_mode == EpsMode::RelativeMean ? cost.mean({1, 2}) : cost.amax({1, 2});
    eps = torch::where(scale > 0, scale * opt.eps, torch::ones_like(scale));
  }
  const auto S = cost / eps.view({B, 1, 1});
  auto F = torch::zeros_like(la), G = torch::zeros_like(lb);
  auto iters = torch::full({B}, opt.max_iter, torch::TensorOptions().dtype(torch::kLong).device(cost.device()));
  auto done = torch::zeros({B}, torch::TensorOptions().dtype(torch::kBool).device(cost.device()));
  auto err = torch::full({B}, INFINITY, cost.options());
  // Row error of the current plan (columns are exact after the G update).
  const auto row_error = [&] {
    auto logP = F.unsqueeze(2) + G.unsqueeze(1) - S;
    auto d = torch::logsumexp(logP, 2).exp() - la.exp();
    return opt.stop_norm == StopNorm::L2 ? d.pow(2).sum(1).sqrt() : d.abs().sum(1);
  };
  for (int it = 1; it <= opt.max_iter; ++it) {
    // Problems that have converged keep their potentials.
    auto Fn = la - torch::logsumexp(G.unsqueeze(1) - S, 2);
    auto Gn = lb - torch::logsumexp(Fn.unsqueeze(2) - S, 1);
    F = torch::where(done.unsqueeze(1), F, Fn);
    G = torch::where(done.unsqueeze(1), G, Gn);
    if (it % std::max(1, opt.check_every) == 0 || it == opt.max_iter) {
      auto e = row_error();
      auto newly = (~done) & (e <= opt.tol);
      iters = torch::where(newly, torch::full_like(iters, it), iters);
      err = torch::where(done, err, e);
      done = done | newly;
      if (done.all().item<bool>()) break;
    }
  }
  // Zero-weight points: F, G are −inf there; give them the (finite) soft c-transform instead.
  auto ct_f = -torch::logsumexp(G.unsqueeze(1) - S, 2);
  auto ct_g = -torch::logsumexp(F.unsqueeze(2) - S, 1);
  auto logP = F.unsqueeze(2) + G.unsqueeze(1) - S;
  const auto final_err = torch::maximum((torch::logsumexp(logP, 2).exp() - la.exp()).abs().sum(1),
                                        (torch::logsumexp(logP, 1).exp() - lb.exp()).abs().sum(1));
  F = torch::where(la == -INFINITY, ct_f, F);
  G = torch::where(lb == -INFINITY, ct_g, G);
  const int64_t failed = (~done).sum().item<int64_t>();
  if (failed > 0) report_nonconverged(failed, opt.max_iter, final_err.max().item<double>());
  auto plan = opt.log_plan ? logP : logP.exp();
  return {plan, F * eps.unsqueeze(1), G * eps.unsqueeze(1), eps.to(torch::kDouble), iters, final_err, done};
}

}  // namespace

SinkhornResult sinkhorn(const torch::Tensor& cost, const torch::Tensor& log_a, const torch::Tensor& log_b,
                        const SinkhornOptions& opt) {
  check_inputs(cost, log_a, log_b);
  if (!(opt.eps > 0) || !std::isfinite(opt.eps)) throw std::invalid_argument("sinkhorn: eps must be > 0");
  torch::NoGradGuard no_grad;  // the plan is a fixed coupling, never differentiated
  if (cost.device().is_cpu() && !opt.force_generic) return sinkhorn_cpu(cost, log_a, log_b, opt);
  return sinkhorn_generic(cost, log_a, log_b, opt);
}

torch::Tensor uniform_log_weights(int64_t batch, int64_t n, const torch::Tensor& like) {
  return torch::full({batch, n}, -std::log(double(n)), like.options());
}

int64_t sinkhorn_nonconverged_count() { return g_nonconverged.load(); }

}  // namespace otql
