#include "otql/ot/sinkhorn.h"

#include <spdlog/spdlog.h>

#include <atomic>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>
#include <new>
#include <vector>

#include "otql/core/fast_math.h"
#include "otql/ot/sinkhorn_simd.h"

#if defined(__x86_64__) || defined(__SSE2__)
#include <xmmintrin.h>
#define OTQL_HAVE_MXCSR 1
#endif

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

OTQL_MULTIVERSION double cost_scale(EpsMode mode, const float* C, int64_t count) {
  if (mode == EpsMode::RelativeMax) {
    float mx = 0;
#pragma omp simd reduction(max : mx)
    for (int64_t k = 0; k < count; ++k) mx = fm::max(mx, C[k]);
    return mx;
  }
  // Mean in blocks of float partial sums, accumulated in double.
  double acc = 0;
  for (int64_t k0 = 0; k0 < count; k0 += 4096) {
    const int64_t k1 = std::min(count, k0 + 4096);
    float s = 0;
#pragma omp simd reduction(+ : s)
    for (int64_t k = k0; k < k1; ++k) s += C[k];
    acc += s;
  }
  return acc / double(count);
}

double resolve_eps(double eps_opt, EpsMode mode, const float* C, int64_t count) {
  if (mode == EpsMode::Absolute) return eps_opt;
  const double scale = cost_scale(mode, C, count);
  // A zero cost matrix makes every plan optimal; any positive ε then gives the product plan.
  return scale > 0 ? eps_opt * scale : 1.0;
}

// ---- kernels (raw loops, vectorized) ---------------------------------------------------------
// The scaled cost S = C/ε is never stored: kernels read C and multiply by inv = 1/ε, which
// saves a pass over memory and keeps one n×m array fewer in cache.

// K_ij = exp(F_i + G_j − inv·C_ij)
OTQL_MULTIVERSION void rebuild_kernel(float* K, const float* C, float inv, const float* F, const float* G, int n,
                                      int m) {
  for (int i = 0; i < n; ++i) {
    const float fi = F[i];
    float* Ki = K + int64_t(i) * m;
    const float* Ci = C + int64_t(i) * m;
#pragma omp simd
    for (int j = 0; j < m; ++j) Ki[j] = fm::exp(fi + G[j] - inv * Ci[j]);
  }
}

// Log-domain row update F_i = log a_i − LSE_j(G_j − inv·C_ij).
OTQL_MULTIVERSION void logdomain_rows(float* F, const float* C, float inv, const float* G, const float* log_a, int n,
                                      int m) {
  for (int i = 0; i < n; ++i) {
    const float* Ci = C + int64_t(i) * m;
    float mx = kNegInf;
#pragma omp simd reduction(max : mx)
    for (int j = 0; j < m; ++j) mx = fm::max(mx, G[j] - inv * Ci[j]);
    float s = 0;
#pragma omp simd reduction(+ : s)
    for (int j = 0; j < m; ++j) s += fm::exp(G[j] - inv * Ci[j] - mx);
    F[i] = log_a[i] - (mx + std::log(s));
  }
}

// Log-domain column update G_j = log b_j − LSE_i(F_i − inv·C_ij); `mx`, `acc` hold m floats.
OTQL_MULTIVERSION void logdomain_cols(float* G, const float* C, float inv, const float* F, const float* log_b, int n,
                                      int m, float* mx, float* acc) {
  for (int j = 0; j < m; ++j) mx[j] = kNegInf, acc[j] = 0;
  for (int i = 0; i < n; ++i) {
    const float* Ci = C + int64_t(i) * m;
#pragma omp simd
    for (int j = 0; j < m; ++j) mx[j] = fm::max(mx[j], F[i] - inv * Ci[j]);
  }
  for (int i = 0; i < n; ++i) {
    const float* Ci = C + int64_t(i) * m;
#pragma omp simd
    for (int j = 0; j < m; ++j) acc[j] += fm::exp(F[i] - inv * Ci[j] - mx[j]);
  }
  for (int j = 0; j < m; ++j) G[j] = log_b[j] - (mx[j] + std::log(acc[j]));
}

// One fused Sinkhorn iteration over K: u_i = a_i / (K v)_i, then w = Kᵀ u while the rows are
// hot in cache. Rows go in blocks of 4 so the four dot products are independent dependency
// chains (a single-row dot product is latency-bound) and w is loaded/stored once per block.
// Returns false if a row sum under- or overflowed (the caller then stabilizes in log domain).
// The portable version; sinkhorn_simd.h holds the intrinsics versions used where the CPU has them.
OTQL_MULTIVERSION bool fused_row_pass_portable(const float* K, const float* a, const float* v, float* u, float* w, int n,
                                      int m) {
  for (int j = 0; j < m; ++j) w[j] = 0;
  bool ok = true;
  const auto check = [&](float d, float ui) { ok &= (d > 0) & (ui <= std::numeric_limits<float>::max()); };
  int i = 0;
  for (; i + 4 <= n; i += 4) {
    const float* K0 = K + int64_t(i) * m;
    const float* K1 = K0 + m;
    const float* K2 = K1 + m;
    const float* K3 = K2 + m;
    float d0 = 0, d1 = 0, d2 = 0, d3 = 0;
#pragma omp simd reduction(+ : d0, d1, d2, d3)
    for (int j = 0; j < m; ++j) {
      const float vj = v[j];
      d0 += K0[j] * vj, d1 += K1[j] * vj, d2 += K2[j] * vj, d3 += K3[j] * vj;
    }
    const float u0 = a[i] / d0, u1 = a[i + 1] / d1, u2 = a[i + 2] / d2, u3 = a[i + 3] / d3;
    check(d0, u0), check(d1, u1), check(d2, u2), check(d3, u3);
    u[i] = u0, u[i + 1] = u1, u[i + 2] = u2, u[i + 3] = u3;
#pragma omp simd
    for (int j = 0; j < m; ++j) w[j] += u0 * K0[j] + u1 * K1[j] + u2 * K2[j] + u3 * K3[j];
  }
  for (; i < n; ++i) {
    const float* Ki = K + int64_t(i) * m;
    float d = 0;
#pragma omp simd reduction(+ : d)
    for (int j = 0; j < m; ++j) d += Ki[j] * v[j];
    const float ui = a[i] / d;
    check(d, ui);
    u[i] = ui;
#pragma omp simd
    for (int j = 0; j < m; ++j) w[j] += ui * Ki[j];
  }
  return ok;
}

bool fused_row_pass(const float* K, const float* a, const float* v, float* u, float* w, int n, int m) {
  static const sinkhorn_simd::FusedRowPass simd = sinkhorn_simd::fused_row_pass();
  return simd ? simd(K, a, v, u, w, n, m) : fused_row_pass_portable(K, a, v, u, w, n, m);
}

// Start, in one pass over memory: G = 0, F_i from an exact row update
// (F_i = log a_i + inv·min_j C_ij − log Σ_j e^{inv(min − C_ij)}), K = e^{F_i − inv·C_ij}
// (rows sum to a_i), and w = column sums of K. Returns false if C holds NaN/Inf.
OTQL_MULTIVERSION bool init_rows_portable(float* K, const float* C, float inv, float* F, const float* a,
                                          const float* log_a, float* w, int n, int m) {
  for (int j = 0; j < m; ++j) w[j] = 0;
  bool bad = false;
  for (int i = 0; i < n; ++i) {
    const float* Ci = C + int64_t(i) * m;
    float* Ki = K + int64_t(i) * m;
    float mn = std::numeric_limits<float>::max();
    // x − x is NaN exactly for NaN and ±Inf, and a sum holding a NaN stays NaN. Two loops with
    // fm::min: GCC 12 vectorized neither std::min nor an integer `|` reduction of the comparison
    // (that scalar loop was 60 % of the call at n = 256).
#pragma omp simd reduction(min : mn)
    for (int j = 0; j < m; ++j) mn = fm::min(mn, Ci[j]);
    float nan_probe = 0;
#pragma omp simd reduction(+ : nan_probe)
    for (int j = 0; j < m; ++j) nan_probe += Ci[j] - Ci[j];
    bad |= nan_probe != 0.f;
    float s = 0;
#pragma omp simd reduction(+ : s)
    for (int j = 0; j < m; ++j) {
      Ki[j] = fm::exp(inv * (mn - Ci[j]));
      s += Ki[j];
    }
    const float scale = a[i] / s;
#pragma omp simd
    for (int j = 0; j < m; ++j) {
      Ki[j] *= scale;
      w[j] += Ki[j];
    }
    F[i] = log_a[i] + inv * mn - std::log(s);
  }
  return !bad;
}

// Either start leaves diag(u) K diag(1) = the first row update's plan, with K_ij = e^{F_i − inv·C_ij}:
// the portable loop scales K's rows (u = 1), the AVX-512 one carries the scaling in u.
bool init_rows(float* K, const float* C, float inv, float* F, const float* a, const float* log_a, float* u, float* w,
               int n, int m) {
  static const sinkhorn_simd::InitRows simd = sinkhorn_simd::init_rows();
  if (simd) return simd(K, C, inv, F, a, u, w, n, m);
  std::fill(u, u + n, 1.f);
  return init_rows_portable(K, C, inv, F, a, log_a, w, n, m);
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

// v_j = b_j / w_j and the range of v (the caller absorbs or stabilizes when it leaves
// [kAbsorbLo, kAbsorbHi]). Vectorized: in scalar code these 2·m divisions and compares were
// ~10 % of an iteration at n = 256.
OTQL_MULTIVERSION void update_columns(float* v, const float* b, const float* w, int m, float& vmin, float& vmax) {
  float lo = std::numeric_limits<float>::max(), hi = 0;
#pragma omp simd reduction(min : lo) reduction(max : hi)
  for (int j = 0; j < m; ++j) {
    const float x = b[j] / w[j];
    v[j] = x;
    lo = fm::min(lo, x), hi = fm::max(hi, x);
  }
  vmin = lo, vmax = hi;
}

OTQL_MULTIVERSION void value_range(const float* x, int n, float& lo_out, float& hi_out) {
  float lo = std::numeric_limits<float>::max(), hi = 0;
#pragma omp simd reduction(min : lo) reduction(max : hi)
  for (int i = 0; i < n; ++i) lo = fm::min(lo, x[i]), hi = fm::max(hi, x[i]);
  lo_out = lo, hi_out = hi;
}

// Flushes denormals to zero while alive. Converged plans have many entries near the bottom of
// float's range; arithmetic on denormals is slow, and values below 1e-38 carry no mass worth
// keeping.
class DenormalsAreZero {
 public:
#ifdef OTQL_HAVE_MXCSR
  DenormalsAreZero() : saved_(_mm_getcsr()) { _mm_setcsr(saved_ | 0x8040); }  // FTZ | DAZ
  ~DenormalsAreZero() { _mm_setcsr(saved_); }

 private:
  unsigned saved_;
#endif
};

// One problem, compacted to its positive-weight rows and columns. C points at the input cost
// (dense problems) or at a compacted copy; K at the output plan (dense) or at a buffer.
// Buffers keep their capacity across calls (the workspace is per thread), so repeated solves
// do not pay page faults.
// 64-byte aligned float buffers: a 512-bit load from an address 16 bytes past a line boundary
// (where malloc puts a large std::vector) spans two cache lines, and the fused pass over a
// 256 × 256 kernel took 3.6 µs instead of 2.8 (standalone loop, 2026-12-20).
template <class T>
struct CacheLineAllocator {
  using value_type = T;
  CacheLineAllocator() = default;
  template <class U>
  CacheLineAllocator(const CacheLineAllocator<U>&) {}
  T* allocate(size_t n) { return static_cast<T*>(::operator new(n * sizeof(T), std::align_val_t(64))); }
  void deallocate(T* p, size_t) { ::operator delete(p, std::align_val_t(64)); }
  template <class U>
  bool operator==(const CacheLineAllocator<U>&) const { return true; }
  template <class U>
  bool operator!=(const CacheLineAllocator<U>&) const { return false; }
};
using FloatBuffer = std::vector<float, CacheLineAllocator<float>>;

struct Problem {
  int n = 0, m = 0;
  const float* C = nullptr;
  float inv = 1;                        // 1/ε
  float* K = nullptr;
  FloatBuffer Cbuf, Kbuf;
  FloatBuffer log_a, log_b, a, b;
  FloatBuffer F, G, u, v, w;  // absorbed log potentials (units of ε) and scalings
  FloatBuffer bestF, bestG, bestU, bestV, tmp1, tmp2;  // best: potentials and scalings, apart

  void resize(int n_, int m_, float* out, bool own_cost) {
    n = n_, m = m_;
    if (own_cost) Cbuf.resize(size_t(n) * m), C = Cbuf.data();
    if (out) {
      K = out;
    } else {
      Kbuf.resize(size_t(n) * m);
      K = Kbuf.data();
    }
    for (auto* x : {&log_a, &a, &F, &u, &bestF, &bestU}) x->assign(n, 0.f);
    for (auto* x : {&log_b, &b, &G, &v, &w, &bestG, &bestV, &tmp1, &tmp2}) x->assign(m, 0.f);
  }

  void absorb_scalings() {
    for (int i = 0; i < n; ++i) F[i] += std::log(u[i]), u[i] = 1;
    for (int j = 0; j < m; ++j) G[j] += std::log(v[j]), v[j] = 1;
    rebuild_kernel(K, C, inv, F.data(), G.data(), n, m);
  }

  // Exact log-domain half-steps from the current potentials, then a fresh kernel.
  void stabilize_log_domain() {
    logdomain_rows(F.data(), C, inv, G.data(), log_a.data(), n, m);
    logdomain_cols(G.data(), C, inv, F.data(), log_b.data(), n, m, tmp1.data(), tmp2.data());
    rebuild_kernel(K, C, inv, F.data(), G.data(), n, m);
    std::fill(u.begin(), u.end(), 1.f);
    std::fill(v.begin(), v.end(), 1.f);
  }

  // First column update in kernel domain if no column underflowed, else in log domain.
  void initialize() {
    std::fill(G.begin(), G.end(), 0.f);
    if (!init_rows(K, C, inv, F.data(), a.data(), log_a.data(), u.data(), w.data(), n, m))
      throw std::invalid_argument("sinkhorn: cost matrix contains NaN or Inf");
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
  };

  Outcome solve(double tol, int check_every, int check_phase, int max_iter, bool l2_norm) {
    initialize();
    Outcome out;
    float best_err = std::numeric_limits<float>::infinity();
    bool have_best = false;
    for (int it = 1; it <= max_iter; ++it) {
      out.iters = it;
      if (!fused_row_pass(K, a.data(), v.data(), u.data(), w.data(), n, m)) {
        stabilize_log_domain();
        continue;
      }
      if (it % check_every == check_phase % check_every || it == max_iter) {
        // Column violation of diag(u) K diag(v) (rows are exact after the u update).
        float err = 0;
        for (int j = 0; j < m; ++j) {
          const float d = v[j] * w[j] - b[j];
          err += l2_norm ? d * d : std::fabs(d);
        }
        if (l2_norm) err = std::sqrt(err);
        if (std::isfinite(err) && err < best_err) {
          // Copies: the logs that fold the scalings into the potentials are taken only if the
          // best plan is the one returned (n + m logs per improving check: ~2 µs of a 60 µs call at
          // 256 × 256 under perf).
          best_err = err, have_best = true;
          bestF = F, bestG = G, bestU = u, bestV = v;
        }
        if (err <= tol) {
          out.converged = true;
          break;  // keep v: (u, v) has exact rows and columns within tol
        }
      }
      float vmin, vmax, umin, umax;
      update_columns(v.data(), b.data(), w.data(), m, vmin, vmax);
      value_range(u.data(), n, umin, umax);
      if (!(std::isfinite(vmax) && vmin > 0)) {
        stabilize_log_domain();
      } else if (vmax > kAbsorbHi || vmin < kAbsorbLo || umax > kAbsorbHi || umin < kAbsorbLo) {
        absorb_scalings();
      }
    }
    if (out.converged) {
      for (int i = 0; i < n; ++i) F[i] += std::log(u[i]);
      for (int j = 0; j < m; ++j) G[j] += std::log(v[j]);
    } else {
      // Not converged: return the best plan seen (one exact log-domain pass if none was finite).
      if (have_best) {
        for (int i = 0; i < n; ++i) F[i] = bestF[i] + std::log(bestU[i]);
        for (int j = 0; j < m; ++j) G[j] = bestG[j] + std::log(bestV[j]);
      } else {
        stabilize_log_domain();
      }
      rebuild_kernel(K, C, inv, F.data(), G.data(), n, m);
      std::fill(u.begin(), u.end(), 1.f);
      std::fill(v.begin(), v.end(), 1.f);
    }
    // The returned plan and its own L1 error (worse of the two marginals).
    const float row_err = scale_plan(K, u.data(), v.data(), a.data(), tmp1.data(), n, m);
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
  // The CPU solver checks finiteness while it scales the cost (torch::isfinite costs ~2 ms per
  // 1M entries on Debian's LibTorch); other devices check here.
  if (!C.device().is_cpu() && !torch::isfinite(C).all().item<bool>())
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
    thread_local Problem p;
    DenormalsAreZero ftz;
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
        const bool dense = nr == n && mc == m;  // all weights positive: no gather/scatter
        float* P = plan.data_ptr<float>() + bi * int64_t(n) * m;
        p.resize(nr, mc, dense && !opt.log_plan ? P : nullptr, /*own_cost=*/!dense);
        p.inv = inv;
        for (int r = 0; r < nr; ++r) p.log_a[r] = la_n[r], p.a[r] = std::exp(la_n[r]);
        if (dense) {
          p.C = Cb;
        } else {
          // Zero-weight rows/columns still enter the c-transform potentials: check them all.
          for (int64_t k = 0; k < int64_t(n) * m; ++k)
            if (!std::isfinite(Cb[k])) throw std::invalid_argument("sinkhorn: cost matrix contains NaN or Inf");
          for (int r = 0; r < nr; ++r) {
            const float* Crow = Cb + int64_t(rows[r]) * m;
            float* Cc = p.Cbuf.data() + int64_t(r) * mc;
            for (int c = 0; c < mc; ++c) Cc[c] = Crow[cols[c]];
          }
        }
        for (int c = 0; c < mc; ++c) p.log_b[c] = lb_n[c], p.b[c] = std::exp(lb_n[c]);
        const auto res = p.solve(opt.tol, std::max(1, opt.check_every), std::max(0, opt.check_phase),
                                 std::max(1, opt.max_iter),
                                 opt.stop_norm == StopNorm::L2);

        // Scatter back to full size; zero-weight points get the soft c-transform potential.
        float* fb = f.data_ptr<float>() + bi * n;
        float* gb = g.data_ptr<float>() + bi * m;
        if (opt.log_plan) {
          std::fill(P, P + int64_t(n) * m, kNegInf);
          for (int r = 0; r < nr; ++r)
            for (int c = 0; c < mc; ++c)
              P[int64_t(rows[r]) * m + cols[c]] = p.F[r] + p.G[c] - inv * p.C[int64_t(r) * mc + c];
        } else if (dense) {
          // the plan was computed in place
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
    const int every = std::max(1, opt.check_every);
    if (it % every == std::max(0, opt.check_phase) % every || it == opt.max_iter) {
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

EpsMode parse_eps_mode(const std::string& name) {
  if (name == "absolute") return EpsMode::Absolute;
  if (name == "mean") return EpsMode::RelativeMean;
  if (name == "max") return EpsMode::RelativeMax;
  throw std::invalid_argument("eps_mode: '" + name + "' is not one of: absolute, mean, max");
}

torch::Tensor uniform_log_weights(int64_t batch, int64_t n, const torch::Tensor& like) {
  return torch::full({batch, n}, -std::log(double(n)), like.options());
}

int64_t sinkhorn_nonconverged_count() { return g_nonconverged.load(); }

}  // namespace otql
