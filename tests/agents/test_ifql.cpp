// IFQL (agents/ifql.h): the expectile loss and the value/critic targets against their formulas,
// best-of-N by the heads' minimum, and the one-step bandit.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/ifql.h"
#include "tests/agents/bandit.h"

using namespace otql;

TEST_CASE("IFQL: expectile loss, targets from the pre-update networks, best of N by min_k Q", "[agents][ifql]") {
  // L = mean_b |κ − 1(u < 0)|·u², u = q − v.
  auto q = torch::tensor({1.0, -2.0, 0.5}), v = torch::tensor({0.0, 0.0, 1.0});
  const double kappa = 0.8;
  const double want = (0.8 * 1.0 + 0.2 * 4.0 + 0.2 * 0.25) / 3;
  CHECK(IFQLAgent::expectile_loss(q, v, kappa).item<double>() == Approx(want));

  torch::manual_seed(2);
  IFQLConfig cfg;
  cfg.flow.hidden = {16}, cfg.critic.hidden = {16}, cfg.value_hidden = {16};
  cfg.flow.nfe = 2, cfg.num_samples = 6;
  IFQLAgent agent(cfg, testing::bandit_ctx());
  auto& m = agent.net();
  // Inference: the candidate with the highest minimum over the heads.
  auto obs = torch::zeros({3, 1});
  auto noise = torch::randn({3, 6, 1});
  const auto chosen = agent.act_from_noise(obs, noise);
  {
    torch::NoGradGuard g;
    auto s = m->flow->normalizer->forward(obs).repeat_interleave(6, 0);
    auto a = m->flow->integrate(noise.reshape({18, 1}), s, 2);
    auto qmin = std::get<0>(m->critic->forward(s, a).min(0)).view({3, 6});
    for (int64_t b = 0; b < 3; ++b) CHECK(chosen[b][0].item<float>() == Approx(a[b * 6 + qmin[b].argmax().item<int64_t>()][0].item<float>()));
  }
  // The critic's target uses V(s′) from before the update: with bootstrap 1 its loss is
  // mean over heads and rows of (Q − (R + γV(s′)))² summed over the heads.
  auto batch = testing::bandit_batch(16);
  batch.bootstrap = torch::ones({16});
  double want_critic = 0;
  {
    torch::NoGradGuard g;
    auto s = m->flow->normalizer->forward(batch.obs), sn = m->flow->normalizer->forward(batch.next_obs);
    auto y = batch.reward + batch.discount * m->v(sn);
    want_critic = (m->critic->forward(s, batch.actions) - y.unsqueeze(0)).pow(2).sum().item<double>() / 16;
  }
  for (const auto& [k, val] : agent.update(batch))
    if (k == "critic_loss") CHECK(val == Approx(want_critic).epsilon(1e-5));
}

TEST_CASE("IFQL reaches the bandit optimum in a short run", "[agents][ifql][bandit]") {
  torch::manual_seed(9);
  IFQLConfig cfg;
  cfg.flow.hidden = {64, 64}, cfg.critic.hidden = {64, 64}, cfg.value_hidden = {64, 64};
  cfg.flow.nfe = 5, cfg.num_samples = 16;
  cfg.actor_lr = cfg.critic_lr = cfg.value_lr = 1e-3;
  IFQLAgent agent(cfg, testing::bandit_ctx());
  const double err = testing::bandit_error(agent, 500);
  INFO("ifql |a - 0.6| = " << err);
  CHECK(err < 0.25);  // BC of U[−1, 1]: 0.58
}
