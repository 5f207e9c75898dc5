// Critic ensemble: batched heads equal per-head evaluation, pessimistic target, EMA.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <cmath>

#include "otql/nn/critic.h"

using namespace otql;

TEST_CASE("batched ensemble equals evaluating each head on its own", "[critic]") {
  torch::manual_seed(0);
  CriticConfig cfg;
  cfg.num_critics = 3;
  cfg.hidden = {16, 16};
  cfg.layer_norm = true;
  CriticEnsemble q(4, 6, cfg);
  auto s = torch::randn({5, 4}), a = torch::randn({5, 6});
  auto out = q->forward(s, a);
  REQUIRE(out.sizes() == torch::IntArrayRef({3, 5}));
  auto params = q->named_parameters();
  for (int64_t k = 0; k < 3; ++k) {
    auto x = torch::cat({s, a}, 1);
    for (int l = 0; l < 3; ++l) {
      auto w = params["layer" + std::to_string(l) + ".weight"][k];
      auto b = params["layer" + std::to_string(l) + ".bias"][k];
      x = torch::mm(x, w) + b;
      if (l < 2) x = torch::layer_norm(torch::gelu(x), {x.size(-1)});
    }
    CHECK((x.squeeze(1) - out[k]).abs().max().item<float>() < 1e-5);
  }
  CHECK(q->macs_per_sample() == 3 * (10 * 16 + 16 * 16 + 16 * 1));
}

TEST_CASE("pessimistic target is mean - rho * std over heads", "[critic]") {
  auto q = torch::tensor({{1.0f, 4.0f}, {3.0f, 0.0f}});  // [K=2, B=2]
  auto v0 = pessimistic_value(q, 0.0);
  CHECK(v0[0].item<float>() == Approx(2.0));
  CHECK(v0[1].item<float>() == Approx(2.0));
  auto v = pessimistic_value(q, 0.5);
  CHECK(v[0].item<float>() == Approx(2.0 - 0.5 * 1.0));  // population std of {1,3} = 1
  CHECK(v[1].item<float>() == Approx(2.0 - 0.5 * 2.0));  // {4,0}: std 2
}

TEST_CASE("critic.pessimism: qam's mean - rho*std, or the paper's formula read literally (std / sqrt K)", "[critic]") {
  CriticConfig c;
  c.num_critics = 4, c.rho = 0.5;
  CHECK(c.pessimism == "std");
  CHECK(c.target_rho() == 0.5);
  c.pessimism = "std_over_sqrt_k";
  CHECK(c.target_rho() == Approx(0.25));
  // Against the formula γ/K·(ΣQ − ρ·√Σ(Q − Q̄)²) without γ: K = 4 heads {0, 2, 4, 6}.
  auto q = torch::tensor({{0.0f}, {2.0f}, {4.0f}, {6.0f}});
  const double sum = 12, dev = std::sqrt(9.0 + 1 + 1 + 9);
  CHECK(pessimistic_value(q, c.target_rho())[0].item<float>() == Approx((sum - 0.5 * dev) / 4));
}

TEST_CASE("EMA moves the target by tau toward the online network", "[critic]") {
  torch::manual_seed(1);
  CriticConfig cfg;
  cfg.hidden = {8};
  CriticEnsemble online(2, 2, cfg), target(2, 2, cfg);
  auto t0 = target->parameters()[0].clone();
  auto o0 = online->parameters()[0].clone();
  ema_update(*target, *online, 0.25);
  CHECK((target->parameters()[0] - (0.75 * t0 + 0.25 * o0)).abs().max().item<float>() < 1e-6);
  hard_update(*target, *online);
  CHECK((target->parameters()[0] - o0).abs().max().item<float>() == 0.f);
}
