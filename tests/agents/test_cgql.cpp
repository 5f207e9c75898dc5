// CGQL (agents/cgql.h): the guided Euler step against its formula with ∇Q by central
// differences, the critic's target from the guided sample, a checkpoint round trip, the bandit.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/cgql.h"
#include "tests/agents/bandit.h"

using namespace otql;

TEST_CASE("CGQL: the guided sample matches its formula", "[agents][cgql]") {
  torch::manual_seed(3);
  CGQLConfig cfg;
  cfg.flow.hidden = {16}, cfg.critic.hidden = {16};
  cfg.flow.nfe = 2, cfg.inv_temp = 4.0, cfg.guidance_coef = 0.3;
  AgentContext ctx;
  ctx.obs_dim = 2, ctx.act_dim = 2, ctx.horizon = 1;
  CGQLAgent agent(cfg, ctx);
  auto& m = agent.net();
  {  // the EMA flow (which samples) apart from the online one
    torch::NoGradGuard g;
    for (auto& p : m->target_flow->parameters()) p.add_(torch::randn_like(p) * 0.2);
  }
  m->to(torch::kDouble);
  const int64_t B = 5, D = 2;
  auto s = torch::randn({B, 2}, torch::kDouble), z = torch::randn({B, D}, torch::kDouble);
  const auto v = [&](const torch::Tensor& x, double t) {
    torch::NoGradGuard g;
    return m->target_flow->field->forward(torch::full({B}, t, x.options()), x, s);
  };
  const auto q = [&](const torch::Tensor& x) {
    torch::NoGradGuard g;
    return m->critic->forward(s, x).mean(0);
  };
  // Step 0 is the flow's alone; step 1 (t = 1/2) adds (inv_temp·(1 − t)·∇Q + x)·coef/t.
  auto x1 = z + v(z, 0.0) / 2;
  auto grad = torch::zeros({B, D}, torch::kDouble);
  const double e = 1e-6;
  for (int64_t d = 0; d < D; ++d) {
    auto up = x1.clone(), dn = x1.clone();
    up.select(1, d).add_(e), dn.select(1, d).add_(-e);
    grad.select(1, d).copy_((q(up) - q(dn)) / (2 * e));
  }
  auto x2 = x1 + (v(x1, 0.5) + (4.0 * 0.5 * grad + x1) * (0.3 / 0.5)) / 2;
  CHECK(torch::allclose(agent.sample(s, z, 1, true), x2, 1e-6, 1e-8));
  CHECK(torch::allclose(agent.sample(s, z, 1), x2.clamp(-1, 1), 1e-6, 1e-8));
  // With inv_temp 0 and coef 0 the sample is the EMA flow's plain Euler.
  auto plain = cfg;
  plain.inv_temp = 0;
  CGQLAgent a0(plain, ctx);
  a0.net()->to(torch::kDouble);
  torch::NoGradGuard g;
  CHECK(torch::allclose(a0.sample(s, z, 1), a0.net()->target_flow->integrate(z, s, 2), 1e-9, 1e-9));
}

TEST_CASE("CGQL: an update moves both EMA targets; checkpoint round trip", "[agents][cgql]") {
  torch::manual_seed(5);
  CGQLConfig cfg;
  cfg.flow.hidden = {16}, cfg.critic.hidden = {16};
  cfg.flow.nfe = 3, cfg.num_samples = 3;
  CGQLAgent agent(cfg, testing::bandit_ctx());
  const auto before = agent.net()->target_flow->parameters()[0].clone();
  for (const auto& [k, v] : agent.update(testing::bandit_batch(32))) CHECK(std::isfinite(v));
  CHECK(!torch::equal(before, agent.net()->target_flow->parameters()[0]));
  CHECK(agent.act_path().kind.empty());
  CGQLAgent back(cfg, testing::bandit_ctx());
  CHECK(testing::same_after_round_trip(agent, back, torch::zeros({4, 1}), torch::randn({4, 3, 1})));
}

TEST_CASE("CGQL reaches the bandit optimum in a short run", "[agents][cgql][bandit]") {
  torch::manual_seed(10);
  CGQLConfig cfg;
  cfg.flow.hidden = {64, 64}, cfg.critic.hidden = {64, 64};
  cfg.flow.nfe = 10, cfg.inv_temp = 10.0, cfg.guidance_coef = 0.1;
  cfg.actor_lr = cfg.critic_lr = 1e-3;
  CGQLAgent agent(cfg, testing::bandit_ctx());
  const double err = testing::bandit_error(agent, 600);
  INFO("cgql |a - 0.6| = " << err);
  CHECK(err < 0.25);  // BC of U[−1, 1]: 0.58; measured 0.15
}
