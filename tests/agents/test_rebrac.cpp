// ReBRAC (agents/rebrac.h): the actor loss against its formula, the targets' EMA period, the
// noisy actions' bounds, and the one-step bandit.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/rebrac.h"
#include "tests/agents/bandit.h"

using namespace otql;

TEST_CASE("ReBRAC: Q-normalized actor loss with BC, targets every actor_freq steps, clipped noise", "[agents][rebrac]") {
  torch::manual_seed(12);
  ReBRACConfig cfg;
  cfg.actor_hidden = {16}, cfg.critic.hidden = {16};
  cfg.critic.num_critics = 3, cfg.critic.rho = 0.5;
  cfg.alpha_actor = 0.7, cfg.actor_noise = 0.3, cfg.actor_noise_clip = 0.2, cfg.actor_freq = 2;
  ReBRACAgent agent(cfg, testing::bandit_ctx());
  auto& m = agent.net();
  {  // the critic's output layer starts at zero: give it a slope in the action
    torch::NoGradGuard g;
    for (auto& p : m->critic->parameters()) p.add_(torch::randn_like(p) * 0.3);
  }
  auto b = testing::bandit_batch(32);
  b.valid = torch::ones({32, 1});
  b.valid[3][0] = 0;  // that chunk's BC term drops out
  auto s = m->normalizer->forward(b.obs);
  double want = 0;
  {
    torch::NoGradGuard g;
    auto a = torch::tanh(m->actor->forward(s));
    auto qk = m->critic->forward(s, a);
    auto q = qk.mean(0) - 0.5 * qk.std(0, /*unbiased=*/false);
    const double lam = 1.0 / q.abs().mean().item<double>();
    auto bc = ((a - b.actions).pow(2).sum(1) * b.valid.select(1, 0)).mean();
    want = (-(lam * q).mean() + 0.7 * bc).item<double>();
  }
  CHECK(agent.actor_loss(b, s).item<double>() == Approx(want).epsilon(1e-5));
  // Targets move on every second update only.
  const auto t0 = m->target_actor->parameters().back().clone();  // the output bias (the bandit's s is 0)
  agent.update(b);
  CHECK(torch::equal(t0, m->target_actor->parameters().back()));
  agent.update(b);
  CHECK(!torch::equal(t0, m->target_actor->parameters().back()));
  // Acting: tanh(π(s)) + noise clipped to ±0.2, then to [−1, 1].
  auto obs = torch::zeros({4, 1});
  auto big = torch::full({4, 1, 1}, 10.0);
  torch::Tensor mu;
  {
    torch::NoGradGuard g;
    mu = torch::tanh(m->actor->forward(m->normalizer->forward(obs)));
  }
  CHECK(torch::allclose(agent.act_from_noise(obs, big), (mu + 0.2).clamp(-1, 1)));
}

TEST_CASE("ReBRAC reaches the bandit optimum in a short run", "[agents][rebrac][bandit]") {
  torch::manual_seed(13);
  ReBRACConfig cfg;
  cfg.actor_hidden = {64, 64}, cfg.critic.hidden = {64, 64};
  cfg.actor_noise = 0.0;  // deterministic acting (reproduce.py's puzzle / cube-double setting)
  cfg.actor_lr = cfg.critic_lr = 3e-3;  // the actor starts at 0.01 of its scale: tanh⁻¹(0.6) = 0.69 is far
  ReBRACAgent agent(cfg, testing::bandit_ctx());
  const double err = testing::bandit_error(agent, 600);
  INFO("rebrac |a - 0.6| = " << err);
  CHECK(err < 0.2);  // BC of U[−1, 1]: 0.58
}
