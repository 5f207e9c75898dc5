// FAWAC (agents/fawac.h): the weights against their formula from the pre-update networks, the
// value's regression target, and the one-step bandit.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/fawac.h"
#include "tests/agents/bandit.h"

using namespace otql;

TEST_CASE("FAWAC: weights min(exp(inv_temp (Q - V)), w_max) and V regressed on every target head", "[agents][fawac]") {
  torch::manual_seed(4);
  FAWACConfig cfg;
  cfg.flow.hidden = {16}, cfg.critic.hidden = {16}, cfg.value_hidden = {16};
  cfg.flow.nfe = 2, cfg.inv_temp = 3.0, cfg.w_max = 1.5;
  FAWACAgent agent(cfg, testing::bandit_ctx());
  auto& m = agent.net();
  auto b = testing::bandit_batch(64);
  auto s = m->flow->normalizer->forward(b.obs);
  torch::Tensor want, want_v;
  {
    torch::NoGradGuard g;
    want = torch::clamp_max(torch::exp(3.0 * (m->critic->forward(s, b.actions).mean(0) - m->v(s))), 1.5);
    want_v = (m->target_critic->forward(s, b.actions) - m->v(s).unsqueeze(0)).pow(2).mean();
  }
  CHECK(torch::allclose(agent.weights(s, b.actions), want));
  CHECK(want.max().item<double>() <= 1.5);
  for (const auto& [k, v] : agent.update(b)) {
    if (k == "value_loss") CHECK(v == Approx(want_v.item<double>()).epsilon(1e-5));
    if (k == "weight_mean") CHECK(v == Approx(want.mean().item<double>()).epsilon(1e-5));
  }
}

TEST_CASE("FAWAC reaches the bandit optimum in a short run", "[agents][fawac][bandit]") {
  torch::manual_seed(10);
  FAWACConfig cfg;
  cfg.flow.hidden = {64, 64}, cfg.critic.hidden = {64, 64}, cfg.value_hidden = {64, 64};
  cfg.flow.nfe = 5, cfg.inv_temp = 10.0;
  cfg.actor_lr = cfg.critic_lr = cfg.value_lr = 1e-3;
  FAWACAgent agent(cfg, testing::bandit_ctx());
  const double err = testing::bandit_error(agent, 600);
  INFO("fawac |a - 0.6| = " << err);
  CHECK(err < 0.3);  // BC of U[−1, 1]: 0.58
}
