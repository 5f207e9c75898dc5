// QSM and DAC (agents/qsm.h): the β-schedules, the DDPM sampler in both clip modes, the actor
// losses with ∇Q̄ by central differences, a checkpoint round trip and the one-step bandit.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <cmath>

#include "agents/qsm.h"
#include "tests/agents/bandit.h"

using namespace otql;

namespace {
QSMConfig tiny(bool dac) {
  QSMConfig cfg = dac ? QSMConfig(DACConfig()) : QSMConfig();
  cfg.actor_hidden = {16, 16}, cfg.critic.hidden = {16};
  cfg.diffusion_steps = 3, cfg.time_dim = 8;
  cfg.inv_temp = 2.5, cfg.alpha = 0.7;
  return cfg;
}
}  // namespace

TEST_CASE("QSM: beta schedules as utils/diffusion.py", "[agents][qsm]") {
  // vp: β_t = 1 − exp(−0.1/T − 4.95·(2t − 1)/T²).
  const auto vp = diffusion_betas("vp", 10);
  REQUIRE(vp.size() == 10);
  CHECK(vp[0] == Approx(1 - std::exp(-0.01 - 4.95 * 1 / 100.0)));
  CHECK(vp[9] == Approx(1 - std::exp(-0.01 - 4.95 * 19 / 100.0)));
  const auto lin = diffusion_betas("linear", 5);
  CHECK(lin.front() == Approx(1e-4));
  CHECK(lin.back() == Approx(2e-2));
  CHECK(lin[2] == Approx((1e-4 + 2e-2) / 2));
  const auto cos = diffusion_betas("cosine", 4);
  const auto ac = [](double t) { return std::pow(std::cos((t + 0.008) / 1.008 * M_PI / 2), 2); };
  CHECK(cos[1] == Approx(1 - ac(0.5) / ac(0.25)));
  CHECK_THROWS_WITH(diffusion_betas("sigmoid", 4), Catch::Contains("agent.beta_schedule"));
  QSMAgent agent(tiny(false), testing::bandit_ctx());
  const auto& ah = agent.alpha_hats();
  REQUIRE(ah.size() == 4);
  CHECK(ah[0] == 1.0);  // β_0 = 0
  const auto b = diffusion_betas("vp", 3);
  CHECK(ah[3] == Approx((1 - b[0]) * (1 - b[1]) * (1 - b[2])));
}

TEST_CASE("QSM / DAC: the sampler and the actor losses match their formulas", "[agents][qsm]") {
  for (bool dac : {false, true}) {
    INFO((dac ? "dac" : "qsm"));
    torch::manual_seed(dac ? 5 : 4);
    const auto cfg = tiny(dac);
    AgentContext ctx;
    ctx.obs_dim = 2, ctx.act_dim = 2, ctx.horizon = 1;
    QSMAgent agent(cfg, ctx);
    auto& m = agent.net();
    {
      torch::NoGradGuard g;
      for (auto& p : m->target_critic->parameters()) p.add_(torch::randn_like(p) * 0.3);
    }
    m->to(torch::kDouble);
    const int64_t B = 4, D = 2, T = 3;
    const auto& ah = agent.alpha_hats();
    std::vector<double> beta{0};
    for (double x : diffusion_betas("vp", T)) beta.push_back(x);
    auto s = torch::randn({B, 2}, torch::kDouble), xT = torch::randn({B, D}, torch::kDouble) * 2,
         z = torch::randn({T - 1, B, D}, torch::kDouble);
    const auto eps_hat = [&](const torch::Tensor& x, double t) {
      torch::NoGradGuard g;
      return m->actor->forward(s, x, torch::full({B, 1}, t, torch::kDouble));
    };
    auto x = xT;
    for (int64_t t = T; t >= 1; --t) {
      auto x0 = (x - std::sqrt(1 - ah[t]) * eps_hat(x, double(t))) / std::sqrt(ah[t]);
      if (dac) {
        x0 = x0.clamp(-1, 1);
        x = (std::sqrt(ah[t - 1]) * beta[t] * x0 + std::sqrt(1 - beta[t]) * (1 - ah[t - 1]) * x) / (1 - ah[t]);
      } else {
        x = x0;
      }
      if (t > 1) x = x + std::sqrt(beta[t]) * z[T - t];
      if (!dac) x = x.clamp(-1, 1);
    }
    CHECK(torch::allclose(agent.sample(s, xT, z), x, 1e-9, 1e-9));
    // The losses at given t and ε, ∇Q̄ by central differences; the last row's chunk invalid.
    ChunkBatch b = testing::bandit_batch(B);
    b.obs = torch::zeros({B, 2}, torch::kDouble);
    b.actions = (torch::rand({B, D}, torch::kDouble) * 2 - 1);
    b.valid = torch::ones({B, 1}, torch::kDouble);
    b.valid[B - 1][0] = 0;
    auto t = torch::tensor({1, 3, 2, 3}, torch::kLong);
    auto eps = torch::randn({B, D}, torch::kDouble);
    auto terms = agent.actor_terms(b, s, t, eps);
    double bc = 0, act = 0;
    for (int64_t i = 0; i < B - 1; ++i) {
      const int64_t ti = t[i].item<int64_t>();
      auto si = s.slice(0, i, i + 1);
      auto xt = std::sqrt(ah[ti]) * b.actions.slice(0, i, i + 1) + std::sqrt(1 - ah[ti]) * eps.slice(0, i, i + 1);
      torch::Tensor e_hat, grad = torch::zeros({1, D}, torch::kDouble);
      {
        torch::NoGradGuard g;
        e_hat = m->actor->forward(si, xt, torch::full({1, 1}, double(ti), torch::kDouble));
        for (int64_t d = 0; d < D; ++d) {
          auto up = xt.clone(), dn = xt.clone();
          up[0][d] += 1e-6, dn[0][d] -= 1e-6;
          grad[0][d] = ((m->target_critic->forward(si, up).mean(0) - m->target_critic->forward(si, dn).mean(0)) / 2e-6).item<double>();
        }
      }
      bc += (eps.slice(0, i, i + 1) - e_hat).pow(2).mean().item<double>() / B;
      act += (dac ? (std::sqrt(1 - ah[ti]) * grad * e_hat).mean() : (-2.5 * grad - e_hat).pow(2).mean()).item<double>() / B;
    }
    CHECK(terms.bc.item<double>() == Approx(bc).epsilon(1e-6));
    CHECK(terms.actor.item<double>() == Approx(act).epsilon(1e-5));
    CHECK(terms.total.item<double>() == Approx(0.7 * bc + act).epsilon(1e-5));
  }
}

TEST_CASE("QSM: acting from given noise; checkpoint round trip", "[agents][qsm]") {
  torch::manual_seed(6);
  const auto cfg = tiny(false);
  QSMAgent agent(cfg, testing::bandit_ctx());
  for (int k = 0; k < 3; ++k)
    for (const auto& [key, v] : agent.update(testing::bandit_batch(32))) CHECK(std::isfinite(v));
  auto obs = torch::zeros({4, 1}), noise = torch::randn({4, 1, 3});  // [E, 1, T·D]
  {
    torch::NoGradGuard g;
    auto rows = noise.view({4, 3});
    auto z = rows.slice(1, 1, 3).reshape({4, 2, 1}).transpose(0, 1);
    CHECK(torch::allclose(agent.act_from_noise(obs, noise), agent.sample(agent.net()->normalizer->forward(obs), rows.slice(1, 0, 1), z)));
  }
  CHECK(agent.act_path().kind.empty());
  QSMAgent back(cfg, testing::bandit_ctx());
  CHECK(testing::same_after_round_trip(agent, back, obs, noise));
}

TEST_CASE("QSM and DAC reach the bandit optimum in a short run", "[agents][qsm][bandit]") {
  for (bool dac : {false, true}) {
    torch::manual_seed(10);
    QSMConfig cfg = dac ? QSMConfig(DACConfig()) : QSMConfig();
    cfg.actor_hidden = {64, 64}, cfg.critic.hidden = {64, 64};
    cfg.inv_temp = 10.0, cfg.alpha = dac ? 0.1 : 10.0;  // DAC: its pull is √(1 − ᾱ)·∇Q, small here; a light BC
    cfg.actor_lr = cfg.critic_lr = 1e-3;
    QSMAgent agent(cfg, testing::bandit_ctx());
    const double err = testing::bandit_error(agent, 800);
    INFO((dac ? "dac" : "qsm") << " |a - 0.6| = " << err);
    CHECK(err < 0.25);  // BC of U[−1, 1]: 0.58
  }
}
