// SAC (agents/sac.h): the target, actor and temperature losses against their formulas on a
// fixed batch, deterministic evaluation acting, the heads' init, a round trip, the bandit.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <cmath>

#include "agents/sac.h"
#include "otql/nn/tanh_gaussian.h"
#include "tests/agents/bandit.h"

using namespace otql;

TEST_CASE("SAC: the critic's target and loss, the actor and the temperature match their formulas", "[agents][sac]") {
  torch::manual_seed(3);
  SACConfig cfg;
  cfg.actor_hidden = {16}, cfg.critic.hidden = {16};
  AgentContext ctx;
  ctx.obs_dim = 3, ctx.act_dim = 2, ctx.horizon = 1;
  SACAgent agent(cfg, ctx);
  auto& m = agent.net();
  CHECK(agent.target_entropy() == -1.0);  // −0.5·|A|
  {
    torch::NoGradGuard g;
    for (auto& p : m->target_critic->parameters()) p.add_(torch::randn_like(p) * 0.3);
    m->log_alpha.fill_(std::log(0.4));
  }
  // The heads start small: variance scaling 0.01 over fan_avg = (16 + 2)/2.
  const auto w = m->actor->parameters()[m->actor->parameters().size() - 2];
  CHECK(w.abs().max().item<double>() <= std::sqrt(3 * 0.01 / 9.0) + 1e-7);
  const int64_t B = 16;
  ChunkBatch b;
  b.obs = torch::randn({B, 3}), b.next_obs = torch::randn({B, 3});
  b.actions = torch::rand({B, 2}) * 2 - 1;
  b.reward = torch::randn({B}), b.discount = torch::full({B}, 0.99);
  b.bootstrap = (torch::rand({B}) > 0.3).to(torch::kFloat);
  b.valid = torch::ones({B, 1}), b.is_online = torch::zeros({B}, torch::kBool);
  // The same draws by hand: a′ first (the target), then a (the actor).
  torch::manual_seed(21);
  torch::Tensor y, actor_loss, alpha_loss, critic_loss;
  {
    torch::NoGradGuard g;
    auto s = m->normalizer->forward(b.obs), sn = m->normalizer->forward(b.next_obs);
    auto next = tanh_gaussian_sample(m->actor, sn, -5);
    auto qn = std::get<0>(m->target_critic->forward(sn, next.value).min(0));
    y = b.reward + 0.99 * b.bootstrap * (qn - 0.4 * next.log_prob);
    auto a = tanh_gaussian_sample(m->actor, s, -5);
    actor_loss = (0.4 * a.log_prob - std::get<0>(m->critic->forward(s, a.value).min(0))).mean();
    alpha_loss = 0.4 * (-a.log_prob.mean() - (-1.0));
    critic_loss = (m->critic->forward(s, b.actions) - y.unsqueeze(0)).pow(2).mean(1).sum();
  }
  torch::manual_seed(21);
  Metrics got = agent.update(b);
  const auto metric = [&](const std::string& k) {
    for (const auto& [key, v] : got)
      if (key == k) return v;
    FAIL("no metric " << k);
    return 0.0;
  };
  CHECK(metric("actor_loss") == Approx(actor_loss.item<double>()).epsilon(1e-5));
  CHECK(metric("critic_loss") == Approx(critic_loss.item<double>()).epsilon(1e-5));
  CHECK(metric("alpha") == Approx(0.4));
  CHECK(metric("entropy") - (-1.0) == Approx(alpha_loss.item<double>() / 0.4).epsilon(1e-5));  // α·(H − H̄)
}

TEST_CASE("SAC: acting samples, evaluating takes tanh(mu); round trip", "[agents][sac]") {
  torch::manual_seed(4);
  SACConfig cfg;
  cfg.actor_hidden = {16}, cfg.critic.hidden = {16};
  SACAgent agent(cfg, testing::bandit_ctx());
  for (int k = 0; k < 5; ++k) agent.update(testing::bandit_batch(32));
  auto obs = torch::zeros({4, 1}), noise = torch::randn({4, 1, 1});
  auto& m = agent.net();
  torch::Tensor mu, log_std;
  {
    torch::NoGradGuard g;
    std::tie(mu, log_std) = tanh_gaussian_params(m->actor, m->normalizer->forward(obs), -5);
  }
  CHECK(torch::allclose(agent.act_from_noise(obs, noise), torch::tanh(mu + log_std.exp() * noise.view({4, 1}))));
  agent.set_evaluating(true);
  CHECK(torch::allclose(agent.act_from_noise(obs, noise), torch::tanh(mu)));
  CHECK(torch::allclose(agent.act(obs), torch::tanh(mu)));
  agent.set_evaluating(false);
  SACAgent back(cfg, testing::bandit_ctx());
  CHECK(testing::same_after_round_trip(agent, back, obs, noise));
}

TEST_CASE("SAC reaches the bandit optimum in a short run", "[agents][sac][bandit]") {
  torch::manual_seed(11);
  SACConfig cfg;
  cfg.actor_hidden = {64, 64}, cfg.critic.hidden = {64, 64};
  cfg.lr = 1e-3;
  SACAgent agent(cfg, testing::bandit_ctx());
  for (int k = 0; k < 800; ++k) agent.update(testing::bandit_batch(256));
  agent.set_evaluating(true);
  const double err = (agent.act(torch::zeros({100, 1})) - 0.6).abs().mean().item<double>();
  INFO("sac |tanh(mu) - 0.6| = " << err);
  CHECK(err < 0.25);  // BC-free: a uniform policy's E|a − 0.6| is 0.58
}
