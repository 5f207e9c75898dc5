// Sinkhorn, exact OT and the couplings.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <tuple>

#include "otql/core/errors.h"
#include "otql/ot/coupling.h"
#include "otql/ot/exact_ot.h"
#include "otql/core/fast_math.h"
#include "otql/ot/sinkhorn.h"
#include "otql/ot/sinkhorn_simd.h"

using namespace otql;

namespace {
torch::Tensor random_costs(int64_t B, int64_t n, int64_t m, int64_t d) {
  auto x = torch::randn({B, n, d}), y = torch::randn({B, m, d}) + 0.3;
  std::vector<torch::Tensor> cs;
  for (int64_t b = 0; b < B; ++b) cs.push_back(squared_distances(x[b], y[b]));
  return torch::stack(cs);
}

double l1_marginal_error(const torch::Tensor& plan, const torch::Tensor& log_a, const torch::Tensor& log_b) {
  auto a = log_a - torch::logsumexp(log_a, 1, true);
  auto b = log_b - torch::logsumexp(log_b, 1, true);
  auto ea = (plan.sum(2) - a.exp()).abs().sum(1).max().item<double>();
  auto eb = (plan.sum(1) - b.exp()).abs().sum(1).max().item<double>();
  return std::max(ea, eb);
}
}  // namespace

TEST_CASE("fast exp matches std::exp to float precision", "[sinkhorn]") {
  double worst = 0;
  for (float x = -87.0f; x <= 88.0f; x += 0.0137f)
    worst = std::max(worst, std::fabs(double(fm::exp(x)) - std::exp(double(x))) / std::exp(double(x)));
  CHECK(worst < 5e-7);
  CHECK(fm::exp(-100.f) == 0.0f);
  CHECK(fm::exp(0.f) == Approx(1.0f));
}

TEST_CASE("the intrinsics Sinkhorn pass computes u = a / Kv and w = K^T u for every tail shape", "[sinkhorn]") {
  const auto pass = sinkhorn_simd::fused_row_pass();
  INFO("ISA picked: " << sinkhorn_simd::fused_row_pass_isa());
  if (!pass) {
    SUCCEED("this CPU has neither AVX-512 nor AVX2+FMA: the portable loop runs (covered by the solver tests)");
    return;
  }
  torch::manual_seed(7);
  for (int n : {1, 3, 4, 5, 9, 64}) {
    for (int m : {1, 7, 8, 15, 16, 17, 31, 33, 40, 256}) {
      auto K = torch::rand({n, m}) + 0.01, a = torch::rand({n}) + 0.1, v = torch::rand({m}) + 0.1;
      std::vector<float> u(n), w(m + 1, -7.f);  // one guard element after w
      REQUIRE(pass(K.data_ptr<float>(), a.data_ptr<float>(), v.data_ptr<float>(), u.data(), w.data(), n, m));
      auto Kd = K.to(torch::kDouble);
      auto ud = a.to(torch::kDouble) / Kd.matmul(v.to(torch::kDouble));
      auto wd = Kd.t().matmul(ud);
      for (int i = 0; i < n; ++i) REQUIRE(u[i] == Approx(ud[i].item<double>()).epsilon(1e-5));
      for (int j = 0; j < m; ++j) REQUIRE(w[j] == Approx(wd[j].item<double>()).epsilon(1e-5));
      REQUIRE(w[m] == -7.f);  // the masked tail wrote nothing past the row
    }
  }
  // A zero row sum (an underflowed row) is reported, as by the portable loop.
  std::vector<float> K(4 * 16, 1.f), a(4, 0.25f), v(16, 1.f), u(4), w(16);
  std::fill(K.begin() + 16, K.begin() + 32, 0.f);
  REQUIRE_FALSE(pass(K.data(), a.data(), v.data(), u.data(), w.data(), 4, 16));
}

TEST_CASE("the intrinsics Sinkhorn start matches its definition for every tail shape", "[sinkhorn]") {
  const auto init = sinkhorn_simd::init_rows();
  if (!init) {
    SUCCEED("no AVX-512 here: the portable start runs (covered by the solver tests)");
    return;
  }
  torch::manual_seed(8);
  for (int n : {1, 4, 5, 9, 64}) {
    for (int m : {1, 15, 16, 17, 40, 256}) {
      auto C = (torch::rand({n, m}) * 30).contiguous();
      auto la = torch::log_softmax(torch::randn({n}), 0), a = la.exp();
      const float inv = 0.7f;
      std::vector<float> K(size_t(n) * m + 1, -7.f), F(n), u(n + 1, -7.f), w(m + 1, -7.f);
      REQUIRE(init(K.data(), C.data_ptr<float>(), inv, F.data(), a.data_ptr<float>(), u.data(), w.data(), n, m));
      // K unscaled, the row scaling in u: K = e^{inv·(mn − C)}, F = inv·mn, u = a / rowsum(K), w = Kᵀu.
      auto Cd = C.to(torch::kDouble);
      auto mn = std::get<0>(Cd.min(1, true));
      auto E = (double(inv) * (mn - Cd)).exp();
      auto ud = a.to(torch::kDouble) / E.sum(1);
      auto Fd = double(inv) * mn.squeeze(1);
      auto wd = (E * ud.unsqueeze(1)).sum(0);
      for (int i = 0; i < n; ++i) {
        REQUIRE(F[i] == Approx(Fd[i].item<double>()).margin(1e-5));
        REQUIRE(u[i] == Approx(ud[i].item<double>()).epsilon(2e-6));
        for (int j = 0; j < m; ++j)
          REQUIRE(K[size_t(i) * m + j] == Approx(E[i][j].item<double>()).epsilon(2e-6).margin(1e-30));
      }
      for (int j = 0; j < m; ++j) REQUIRE(w[j] == Approx(wd[j].item<double>()).epsilon(1e-5));
      REQUIRE(u[n] == -7.f);
      REQUIRE(K[size_t(n) * m] == -7.f);
      REQUIRE(w[m] == -7.f);
    }
  }
  for (int rows : {3, 4, 9}) {  // the bad entry in a lone row, in a block of 4, in the block after
    std::vector<float> C(size_t(rows) * 17, 1.f), K(size_t(rows) * 17), F(rows), a(rows, 1.f / float(rows)), u(rows),
        w(17);
    for (float bad : {std::numeric_limits<float>::quiet_NaN(), std::numeric_limits<float>::infinity()}) {
      C[size_t(rows - 1) * 17 + 16] = bad;  // in the masked tail of the last row
      REQUIRE_FALSE(init(K.data(), C.data(), 1.f, F.data(), a.data(), u.data(), w.data(), rows, 17));
    }
  }
}

TEST_CASE("Sinkhorn meets the marginal tolerance on random batched problems", "[sinkhorn]") {
  torch::manual_seed(1);
  for (double eps : {0.1, 0.01, 0.001}) {
    for (bool generic : {false, true}) {
      auto C = random_costs(4, 48, 40, 3);
      auto la = torch::log_softmax(torch::randn({4, 48}), 1);
      auto lb = torch::log_softmax(torch::randn({4, 40}), 1);
      SinkhornOptions o;
      o.eps = eps;
      o.tol = 1e-4;
      o.max_iter = 20000;
      o.force_generic = generic;
      auto r = sinkhorn(C, la, lb, o);
      INFO("eps " << eps << " generic " << generic);
      CHECK(r.converged.all().item<bool>());
      CHECK(torch::isfinite(r.plan).all().item<bool>());
      CHECK(torch::isfinite(r.f).all().item<bool>());
      CHECK(torch::isfinite(r.g).all().item<bool>());
      CHECK(l1_marginal_error(r.plan, la, lb) <= 1e-4 * 1.05);
      CHECK(r.marginal_err.max().item<double>() <= 1e-4 * 1.05);
      // Potentials reproduce the plan: Γ = exp((f + g − C)/ε).
      auto eps_t = r.eps.to(torch::kFloat).view({-1, 1, 1});
      auto rebuilt = ((r.f.unsqueeze(2) + r.g.unsqueeze(1) - C) / eps_t).exp();
      CHECK((rebuilt - r.plan).abs().max().item<double>() < 1e-5);
    }
  }
}

TEST_CASE("Sinkhorn checks the marginals on the check_phase schedule (POT's: 1, 11, 21, ...)", "[sinkhorn]") {
  torch::manual_seed(4);
  auto C = random_costs(3, 32, 32, 3);
  auto la = torch::log_softmax(torch::randn({3, 32}), 1);
  auto lb = torch::log_softmax(torch::randn({3, 32}), 1);
  for (bool generic : {false, true})
    for (int phase : {0, 1, 3}) {
      SinkhornOptions o;
      o.eps = 0.1, o.tol = 1e-4, o.max_iter = 5000, o.check_every = 10, o.check_phase = phase;
      o.force_generic = generic;
      const auto r = sinkhorn(C, la, lb, o);
      INFO("generic " << generic << " phase " << phase);
      REQUIRE(r.converged.all().item<bool>());
      for (int64_t b = 0; b < 3; ++b) CHECK(r.iters[b].item<int64_t>() % 10 == phase);
    }
}

TEST_CASE("Sinkhorn handles zero weights without NaN", "[sinkhorn]") {
  torch::manual_seed(2);
  auto C = random_costs(3, 30, 30, 2);
  auto la = torch::log_softmax(torch::randn({3, 30}), 1);
  auto lb = torch::log_softmax(torch::randn({3, 30}), 1);
  la.index_put_({torch::indexing::Slice(), torch::indexing::Slice(0, 7)}, -INFINITY);
  lb.index_put_({1, torch::indexing::Slice(10, 30)}, -INFINITY);
  for (bool generic : {false, true}) {
    SinkhornOptions o;
    o.eps = 0.001;
    o.tol = 1e-4;
    o.max_iter = 50000;
    o.force_generic = generic;
    auto r = sinkhorn(C, la, lb, o);
    INFO("generic " << generic);
    CHECK(r.converged.all().item<bool>());
    CHECK(torch::isfinite(r.plan).all().item<bool>());
    CHECK(torch::isfinite(r.f).all().item<bool>());
    CHECK(torch::isfinite(r.g).all().item<bool>());
    CHECK(r.plan.index({torch::indexing::Slice(), torch::indexing::Slice(0, 7)}).abs().max().item<float>() == 0.f);
    CHECK(r.plan.index({1, torch::indexing::Slice(), torch::indexing::Slice(10, 30)}).abs().max().item<float>() == 0.f);
    CHECK(l1_marginal_error(r.plan, la, lb) <= 1.05e-4);
  }
}

TEST_CASE("fast CPU Sinkhorn and the generic tensor solver agree", "[sinkhorn]") {
  torch::manual_seed(3);
  auto C = random_costs(2, 64, 64, 4);
  auto la = uniform_log_weights(2, 64, C), lb = uniform_log_weights(2, 64, C);
  SinkhornOptions o;
  o.eps = 0.02;
  o.tol = 1e-6;
  o.max_iter = 20000;
  auto fast = sinkhorn(C, la, lb, o);
  o.force_generic = true;
  auto ref = sinkhorn(C, la, lb, o);
  CHECK((fast.plan - ref.plan).abs().sum().item<double>() < 1e-3);
}

TEST_CASE("non-convergence is reported and the returned plan is finite", "[sinkhorn]") {
  torch::manual_seed(4);
  auto C = random_costs(2, 50, 50, 2);
  auto la = uniform_log_weights(2, 50, C), lb = uniform_log_weights(2, 50, C);
  SinkhornOptions o;
  o.eps = 0.001;
  o.tol = 1e-9;
  o.max_iter = 3;
  const auto before = sinkhorn_nonconverged_count();
  auto r = sinkhorn(C, la, lb, o);
  CHECK_FALSE(r.converged.any().item<bool>());
  CHECK(sinkhorn_nonconverged_count() == before + 2);
  CHECK(torch::isfinite(r.plan).all().item<bool>());
  CHECK(r.marginal_err.max().item<float>() > 0);
}

TEST_CASE("Sinkhorn rejects NaN costs with a clear error", "[sinkhorn]") {
  auto C = torch::rand({1, 8, 8});
  C[0][3][4] = NAN;
  auto la = uniform_log_weights(1, 8, C);
  REQUIRE_THROWS_WITH(sinkhorn(C, la, la), Catch::Contains("NaN"));
}

TEST_CASE("Hungarian finds the optimal permutation (brute force on n = 7)", "[exact]") {
  torch::manual_seed(5);
  for (int trial = 0; trial < 5; ++trial) {
    const int n = 7;
    auto C = torch::rand({n, n}, torch::kDouble);
    std::vector<double> c(C.data_ptr<double>(), C.data_ptr<double>() + n * n);
    std::vector<int> perm(n);
    std::iota(perm.begin(), perm.end(), 0);
    double best = 1e9;
    do best = std::min(best, assignment_cost(c, n, perm));
    while (std::next_permutation(perm.begin(), perm.end()));
    CHECK(assignment_cost(c, n, hungarian(c, n)) == Approx(best).epsilon(1e-12));
  }
}

TEST_CASE("Sinkhorn cost tends to the exact OT cost as eps -> 0", "[sinkhorn][exact]") {
  torch::manual_seed(6);
  const int n = 24;
  auto C = random_costs(1, n, n, 2);
  auto cd = C[0].to(torch::kDouble).contiguous();
  std::vector<double> c(cd.data_ptr<double>(), cd.data_ptr<double>() + n * n);
  const double exact = assignment_cost(c, n, hungarian(c, n));
  auto la = uniform_log_weights(1, n, C);
  double prev_gap = 1e9;
  for (double eps : {0.1, 0.01, 0.001}) {
    SinkhornOptions o;
    o.eps = eps;
    o.tol = 1e-6;
    o.max_iter = 200000;
    auto r = sinkhorn(C, la, la, o);
    const double cost = (r.plan * C).sum().item<double>();
    const double gap = std::fabs(cost - exact) / exact;
    INFO("eps " << eps << " cost " << cost << " exact " << exact);
    CHECK(gap < prev_gap);
    prev_gap = gap;
  }
  CHECK(prev_gap < 0.01);
}

TEST_CASE("tilted weights stay finite at lambda*A = +-1e4", "[coupling]") {
  auto adv = torch::tensor({1e4, -1e4, 0.0, 5e3});
  auto lp = tilted_log_weights(adv, 1.0, 100.0);
  CHECK(torch::isfinite(lp.exp()).all().item<bool>());
  CHECK(lp.exp().sum().item<double>() == Approx(1.0));
  // min(e^{λA}, w_max): the two clamped entries share the mass equally up to e^0 / w_max.
  CHECK(lp.exp()[0].item<double>() == Approx(lp.exp()[3].item<double>()));
  auto w = torch::tensor({-1e4, -1e4, -1e4});
  CHECK(torch::isfinite(tilted_log_weights(w, 1.0, 100.0)).all().item<bool>());
  torch::manual_seed(7);
  auto z = torch::randn({16, 2}), a = torch::randn({16, 2}), c = torch::randn({16, 1});
  CouplingConfig cc;
  cc.kind = "wcot";
  auto r = couple(cc, {z, a, c, torch::full({16}, 1e4) * torch::randn({16}).sign()});
  CHECK(r.z_idx.size(0) == 16);
  CHECK(std::isfinite(r.ess));
}

TEST_CASE("wCOT with growing alpha pairs equal conditions", "[coupling]") {
  torch::manual_seed(8);
  const int64_t n = 128;
  // Four discrete conditions: at large α a noise sample is paired only with targets whose
  // condition equals the one it drew.
  auto cond_id = torch::randint(4, {n}, torch::kLong);
  auto c = torch::nn::functional::one_hot(cond_id, 4).to(torch::kFloat);
  auto a = torch::randn({n, 2});
  auto z = torch::randn({n, 2});
  double prev = -1;
  for (double alpha : {0.0, 1.0, 10.0}) {
    CouplingConfig cc;
    cc.kind = "wcot";
    cc.alpha = alpha;
    cc.lambda = 0.5;
    cc.eps = 0.01;
    double matched = 0;
    const int reps = 5;
    for (int k = 0; k < reps; ++k) {
      auto r = couple(cc, {z, a, c, torch::randn({n})});
      if (alpha == 0.0) {
        // No conditions in the cost: still draw c̄ as the method does, to measure chance level.
        auto cidx = torch::multinomial(r.log_p.exp(), n, true);
        auto cbar = c.index_select(0, cidx).index_select(0, r.z_idx);
        matched += (cbar == c.index_select(0, r.a_idx)).all(1).to(torch::kFloat).mean().item<double>() / reps;
      } else {
        auto cbar = r.cbar.index_select(0, r.z_idx);
        matched += (cbar == c.index_select(0, r.a_idx)).all(1).to(torch::kFloat).mean().item<double>() / reps;
      }
    }
    INFO("alpha " << alpha << " matched " << matched);
    CHECK(matched > prev);
    prev = matched;
  }
  CHECK(prev > 0.97);
}

TEST_CASE("cond_match reports the share of pairs kept within their own state", "[coupling]") {
  torch::manual_seed(9);
  const int64_t n = 128;
  auto c = torch::randn({n, 6});  // distinct states: c̄_i = c_j only for j = the drawn row
  auto a = torch::randn({n, 4});
  auto z = torch::randn({n, 4});
  CouplingConfig cc;
  cc.kind = "wcot";
  cc.lambda = 0.5;
  cc.alpha = 0;
  CHECK(couple(cc, {z, a, c, torch::randn({n})}).cond_match == -1);  // no conditions in the cost
  double prev = -1;
  for (double alpha : {0.3, 1.0, 10.0}) {
    cc.alpha = alpha;
    auto r = couple(cc, {z, a, c, torch::randn({n})});
    // By index: row i's c̄ equals c[a_idx] exactly when it was drawn from the paired target.
    const double by_value =
        (r.cbar.index_select(0, r.z_idx) == c.index_select(0, r.a_idx)).all(1).to(torch::kFloat).mean().item<double>();
    INFO("alpha " << alpha << " cond_match " << r.cond_match);
    CHECK(r.cond_match == Approx(by_value));
    CHECK(r.cond_match > prev);
    prev = r.cond_match;
    // The most any plan with these marginals can keep within states.
    const auto share = torch::bincount(r.cbar_idx, {}, n).to(torch::kFloat) / double(n);
    const double bound = torch::minimum(share, r.log_p.exp()).sum().item<double>();
    CHECK(r.cond_match <= bound + 0.15);  // the pairs are m draws from the plan: ±0.05 of noise
    if (alpha == 10.0) CHECK(r.cond_match > 0.8 * bound);  // near the bound (entropic blur, draw noise)
  }
}

TEST_CASE("targets drawn from the wCOT plan follow p", "[coupling]") {
  torch::manual_seed(9);
  const int64_t n = 32;
  auto a = torch::randn({n, 2}), z = torch::randn({n, 2});
  auto adv = torch::linspace(-2, 2, n);
  CouplingConfig cc;
  cc.kind = "wcot";
  cc.lambda = 1.0;
  cc.alpha = 0;
  cc.tol = 1e-6;
  auto counts = torch::zeros({n}, torch::kDouble);
  const int reps = 400;
  torch::Tensor p;
  for (int k = 0; k < reps; ++k) {
    auto r = couple(cc, {z, a, torch::Tensor(), adv});
    p = r.log_p.exp().to(torch::kDouble);
    counts.index_add_(0, r.a_idx, torch::ones({n}, torch::kDouble));
  }
  auto freq = counts / counts.sum();
  const double tv = 0.5 * (freq - p).abs().sum().item<double>();
  INFO("total variation " << tv);
  CHECK(tv < 0.04);  // 12800 draws: sampling noise alone gives ~0.02
  // Per-row sampling follows p too.
  cc.pair_sampling = "row";
  counts.zero_();
  for (int k = 0; k < reps; ++k) counts.index_add_(0, couple(cc, {z, a, torch::Tensor(), adv}).a_idx,
                                                   torch::ones({n}, torch::kDouble));
  CHECK(0.5 * (counts / counts.sum() - p).abs().sum().item<double>() < 0.04);
}

TEST_CASE("exact coupling is a permutation and OT-CFM pairs shorten paths", "[coupling]") {
  torch::manual_seed(10);
  const int64_t n = 64;
  auto z = torch::randn({n, 2}), a = torch::randn({n, 2}) + 2;
  CouplingConfig cc;
  cc.kind = "exact";
  auto ex = couple(cc, {z, a, torch::Tensor(), torch::Tensor()});
  CHECK(std::get<0>(at::_unique(ex.a_idx)).numel() == n);
  auto cost = [&](const CouplingResult& r) {
    return (z.index_select(0, r.z_idx) - a.index_select(0, r.a_idx)).pow(2).sum(1).mean().item<double>();
  };
  cc.kind = "independent";
  const double indep = cost(couple(cc, {z, a, torch::Tensor(), torch::Tensor()}));
  cc.kind = "ot";
  cc.eps = 0.01;
  const double ot = cost(couple(cc, {z, a, torch::Tensor(), torch::Tensor()}));
  const double exact = cost(ex);
  CHECK(exact < indep);
  CHECK(ot < indep);
  CHECK(ot < exact * 1.3);
}

TEST_CASE("unusable couplings stop with a numerical error instead of drawing from garbage", "[coupling]") {
  torch::manual_seed(4);
  const int64_t n = 16;
  auto z = torch::randn({n, 2}), a = torch::randn({n, 2}), c = torch::randn({n, 3});
  CouplingConfig cc;
  cc.kind = "wcot", cc.lambda = 1.0, cc.w_max = 10.0;
  CHECK_NOTHROW(couple(cc, {z, a, c, torch::randn({n})}));
  // eps far too small: Sinkhorn cannot reach usable marginals (the plan once collapsed onto
  // one target in 16 and trained on).
  auto tiny = cc;
  tiny.eps = 1e-12;
  CHECK_THROWS_AS(couple(tiny, {z, a, c, torch::randn({n})}), NumericalError);
  CHECK_THROWS_WITH(couple(tiny, {z, a, c, torch::randn({n})}), Catch::Contains("coupling.eps"));
  // NaN advantages, NaN samples: named, never passed to torch::multinomial.
  auto adv = torch::randn({n});
  adv[3] = std::nan("");
  CHECK_THROWS_WITH(couple(cc, {z, a, c, adv}), Catch::Contains("advantages"));
  auto zn = z.clone();
  zn[0][1] = std::numeric_limits<float>::infinity();
  CHECK_THROWS_AS(couple(cc, {zn, a, c, torch::randn({n})}), NumericalError);
  auto row = cc;
  row.pair_sampling = "row";
  CHECK_THROWS_AS(couple(row, {zn, a, c, torch::randn({n})}), NumericalError);
}

TEST_CASE("a plan still far off after max_iter is solved once more, longer, before couple() gives up", "[coupling]") {
  torch::manual_seed(6);
  const int64_t n = 64;
  auto z = torch::randn({n, 4}), a = torch::randn({n, 4}) * 3, c = torch::randn({n, 3});
  CouplingConfig cc;
  cc.kind = "wcot", cc.lambda = 3.0, cc.w_max = 10.0, cc.eps = 0.01, cc.tol = 1e-4;
  cc.check_every = 1, cc.max_marginal_error = 0.02;
  // Find the smallest max_iter whose first run misses max_marginal_error.
  cc.max_iter = 1;
  const auto adv = torch::randn({n});
  auto first = cc;
  first.max_iter = 100000;
  const auto full = couple(first, {z, a, c, adv});
  REQUIRE(full.converged);
  REQUIRE(full.sinkhorn_iters > 2 * kRetryIterations);
  cc.max_iter = std::max<int64_t>(1, full.sinkhorn_iters / kRetryIterations + 1);  // one try is too short, the retry long enough
  torch::manual_seed(7);
  const auto r = couple(cc, {z, a, c, adv});
  CHECK(r.retried);
  CHECK(r.sinkhorn_err <= cc.max_marginal_error);
  // Hopeless problems still stop after the retry.
  auto tiny = cc;
  tiny.eps = 1e-12, tiny.max_iter = 10;
  CHECK_THROWS_WITH(couple(tiny, {z, a, c, adv}), Catch::Contains("retry"));
}

TEST_CASE("the fused augmented cost equals the LibTorch expression bit for bit", "[coupling]") {
  torch::manual_seed(9);
  for (auto [m, n, d, dc, alpha] : {std::tuple<int64_t, int64_t, int64_t, int64_t, double>{256, 256, 10, 2, 3.0},
                                    {7, 13, 3, 5, 0.7}, {33, 1, 1, 1, 10.0}, {64, 64, 10, 2, 0.0}}) {
    auto z = torch::randn({m, d}), a = torch::randn({n, d}) * 2 + 0.5;
    auto cbar = torch::randn({m, dc}), c = torch::randn({n, dc});
    // One row equal to a target, so that some entries round below zero and get clamped.
    if (m > 1 && n > 1) z[1] = a[0], cbar[1] = c[0];
    // The reference expression once before it counts: on the Zen 5 of session 15 the first
    // evaluation in the process differed from every later one by an ulp in 526 of 65 536
    // entries at m = n = 256, α = 3 (LibTorch's own run-to-run difference, not the fused
    // loop's: the later evaluations and augmented_cost agreed bit for bit).
    (void)(squared_distances(z, a) + (alpha * alpha) * squared_distances(cbar, c));
    auto want = squared_distances(z, a);
    if (alpha > 0) want = want + (alpha * alpha) * squared_distances(cbar, c);
    auto got = augmented_cost(z, a, cbar, c, alpha);
    INFO("m " << m << " n " << n << " alpha " << alpha);
    CHECK(torch::equal(got, want));
    CHECK(torch::equal(augmented_cost(z, a, {}, {}, alpha), squared_distances(z, a)));
    // The LibTorch path (double) computes the same values.
    CHECK(torch::allclose(augmented_cost(z.to(torch::kDouble), a.to(torch::kDouble), cbar.to(torch::kDouble),
                                         c.to(torch::kDouble), alpha).to(torch::kFloat), want, 1e-5, 1e-4));
  }
  auto z = torch::randn({8, 2}), a = torch::randn({8, 2}), c = torch::randn({8, 3});
  auto cn = c.clone();
  cn[5][0] = std::nan("");
  CHECK_THROWS_AS(augmented_cost(z, a, c, cn, 1.0), NumericalError);
  CHECK_THROWS_WITH(augmented_cost(z, a, c, cn, 1.0), Catch::Contains("cost matrix"));
  CHECK_THROWS_AS(augmented_cost(z.to(torch::kDouble), a.to(torch::kDouble), c.to(torch::kDouble),
                                 cn.to(torch::kDouble), 1.0), NumericalError);
}
