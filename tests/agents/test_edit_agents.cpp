// The edit policy (agents/edit_policy.h) against its formulas, and the agents built on it and
// on QAM's one-step switch: FEdit, QAM-E (qam_edit), QAM-F (qam_fql): acting from given noise,
// the loss terms, checkpoint round trips and the one-step bandit.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <cmath>

#include "agents/fedit.h"
#include "agents/qam.h"
#include "tests/agents/bandit.h"

using namespace otql;

namespace {
double grad_sum(torch::nn::Module& m) {
  double g = 0;
  for (auto& p : m.parameters()) g += p.grad().defined() ? p.grad().abs().sum().item<double>() : 0;
  return g;
}
}  // namespace

TEST_CASE("edit policy: its three losses match their formulas, and only it gets their gradient", "[agents][fedit]") {
  torch::manual_seed(4);
  const int64_t B = 6, do_ = 3, D = 2;
  EditPolicyConfig ec;
  ec.hidden = {8}, ec.scale = 0.3;
  EditPolicy edit(do_, D, ec);
  CriticConfig cc;
  cc.hidden = {8};
  CriticEnsemble critic(do_, D, cc);
  {
    torch::NoGradGuard g;
    edit->log_alpha.fill_(std::log(0.7));
  }
  auto s = torch::randn({B, do_}), a = torch::rand({B, D}) * 2 - 1;
  a.requires_grad_(true);
  torch::manual_seed(11);
  auto t = edit->losses(critic, s, a);
  // The same draw, by hand: u = μ + σ·ε, log π = Σ log N(u; μ, σ) − Σ log(1 − tanh²u).
  torch::manual_seed(11);
  torch::NoGradGuard g;
  auto out = edit->net->forward(torch::cat({s, a}, 1));
  auto mu = out.slice(1, 0, D), log_std = out.slice(1, D, 2 * D).clamp(-20, 2);
  auto u = mu + log_std.exp() * torch::randn_like(mu);
  auto logn = (-0.5 * ((u - mu) / log_std.exp()).pow(2) - log_std - 0.5 * std::log(2 * M_PI)).sum(1);
  auto logp = logn - torch::log(1 - torch::tanh(u).pow(2)).sum(1);
  auto edited = (a + 0.3 * torch::tanh(u)).clamp(-1, 1);
  const double q = -critic->forward(s, edited).mean(0).mean().item<double>();
  const double h = -logp.mean().item<double>();
  CHECK(t.q.item<double>() == Approx(q).epsilon(1e-5));
  CHECK(t.entropy.item<double>() == Approx(0.7 * logp.mean().item<double>()).epsilon(1e-4));
  CHECK(t.entropy_estimate == Approx(h).epsilon(1e-4));
  CHECK(t.alpha.item<double>() == Approx(0.7 * (h - (-0.5 * D))).epsilon(1e-4));
  {
    torch::AutoGradMode on(true);
    t.total.backward();
  }
  CHECK(grad_sum(*edit->net) > 0);
  CHECK(edit->log_alpha.grad().defined());
  CHECK(grad_sum(*critic) == 0);
  CHECK(!a.grad().defined());  // the base action is a constant of the loss
  // Acting: clip(a + scale·tanh(μ + σ·ε)).
  auto eps = torch::randn({B, D});
  CHECK(torch::allclose(edit->apply(s, a.detach(), eps), (a + 0.3 * torch::tanh(mu + log_std.exp() * eps)).clamp(-1, 1)));
}

TEST_CASE("FEdit: acts by flow, edit and best of N from given noise; checkpoint round trip", "[agents][fedit]") {
  torch::manual_seed(6);
  FEditConfig cfg;
  cfg.flow.hidden = {16}, cfg.critic.hidden = {16}, cfg.edit.hidden = {16};
  cfg.flow.nfe = 3, cfg.num_samples = 4, cfg.edit.scale = 0.5;
  FEditAgent agent(cfg, testing::bandit_ctx());
  for (int k = 0; k < 3; ++k) agent.update(testing::bandit_batch(32));
  auto& m = agent.net();
  auto obs = torch::zeros({3, 1});
  auto noise = torch::randn({3, 4, 2});  // [E, N, 2·D]: the flow's noise, then the edit's
  const auto chosen = agent.act_from_noise(obs, noise);
  {
    torch::NoGradGuard g;
    auto s = m->flow->normalizer->forward(obs).repeat_interleave(4, 0);
    auto rows = noise.reshape({12, 2});
    auto a = m->flow->integrate(rows.slice(1, 0, 1), s, 3);
    auto e = m->edit->apply(s, a, rows.slice(1, 1, 2));
    auto q = m->critic->forward(s, e).mean(0).view({3, 4});
    for (int64_t b = 0; b < 3; ++b) CHECK(chosen[b][0].item<float>() == Approx(e[b * 4 + q[b].argmax().item<int64_t>()][0].item<float>()));
  }
  CHECK_THROWS_WITH(agent.act_from_noise(obs, torch::randn({3, 4, 1})), Catch::Contains("noise of shape [3, 4, 2]"));
  CHECK(agent.act_path().kind.empty());  // export refuses it
  FEditAgent back(cfg, testing::bandit_ctx());
  CHECK(testing::same_after_round_trip(agent, back, obs, noise));
}

TEST_CASE("FEdit reaches the bandit optimum in a short run", "[agents][fedit][bandit]") {
  torch::manual_seed(12);
  FEditConfig cfg;
  cfg.flow.hidden = {64, 64}, cfg.critic.hidden = {64, 64}, cfg.edit.hidden = {64, 64};
  cfg.flow.nfe = 5, cfg.edit.scale = 0.5, cfg.num_samples = 8;
  cfg.actor_lr = cfg.critic_lr = cfg.edit.lr = 1e-3;
  FEditAgent agent(cfg, testing::bandit_ctx());
  const double err = testing::bandit_error(agent, 800);
  INFO("fedit |a - 0.6| = " << err);
  CHECK(err < 0.25);  // BC of U[−1, 1]: 0.58
}

TEST_CASE("QAM-F: the one-step policy's loss terms match the formula; it acts; round trip", "[agents][qam]") {
  torch::manual_seed(7);
  QAMFQLConfig cfg;
  cfg.flow.hidden = {16}, cfg.critic.hidden = {16};
  cfg.flow.nfe = 3, cfg.fql_alpha = 5;
  QAMAgent agent(cfg, testing::bandit_ctx());
  auto& m = agent.net();
  REQUIRE(m->one_step);
  auto s = torch::randn({8, 1}), z = torch::randn({8, 1});
  auto t = agent.one_step_terms(s, z);
  {
    torch::NoGradGuard g;
    auto target = m->flow->integrate(z, s, 3);  // the fine flow's ODE, clipped
    auto mu = m->one_step->forward(torch::cat({s, z}, 1));
    const double distill = (mu - target).pow(2).mean().item<double>();
    const double q = -m->critic->forward(s, mu.clamp(-1, 1)).mean(0).mean().item<double>();
    CHECK(t.distill.item<double>() == Approx(distill).epsilon(1e-5));
    CHECK(t.q.item<double>() == Approx(q).epsilon(1e-5));
    CHECK(t.total.item<double>() == Approx(q + 5 * distill).epsilon(1e-5));
  }
  m->zero_grad();
  t.total.backward();
  CHECK(grad_sum(*m->one_step) > 0);
  CHECK(grad_sum(*m->critic) + grad_sum(*m->flow) == 0);
  // It acts: clip(μ_ω(s, z)), the one-step export path.
  auto obs = torch::zeros({4, 1}), noise = torch::randn({4, 1, 1});
  {
    torch::NoGradGuard g;
    auto sn = m->flow->normalizer->forward(obs);
    CHECK(torch::allclose(agent.act_from_noise(obs, noise), m->one_step->forward(torch::cat({sn, noise.view({4, 1})}, 1)).clamp(-1, 1)));
  }
  CHECK(agent.act_path().kind == "one_step");
  agent.update(testing::bandit_batch(32));
  QAMAgent back(cfg, testing::bandit_ctx());
  CHECK(testing::same_after_round_trip(agent, back, obs, noise));
  // Both switches at once are refused, naming the keys.
  QAMConfig both = cfg;
  both.edit.scale = 0.1;
  CHECK_THROWS_WITH(QAMAgent(both, testing::bandit_ctx()), Catch::Contains("agent.fql_alpha and agent.edit.scale"));
}

TEST_CASE("QAM-E acts from flow and edit noise; round trip", "[agents][qam]") {
  torch::manual_seed(9);
  QAMEditConfig cfg;
  cfg.flow.hidden = {16}, cfg.critic.hidden = {16}, cfg.edit.hidden = {16};
  cfg.flow.nfe = 3;
  QAMAgent agent(cfg, testing::bandit_ctx());
  REQUIRE(agent.net()->edit);
  agent.update(testing::bandit_batch(32));
  auto& m = agent.net();
  auto obs = torch::zeros({4, 1}), noise = torch::randn({4, 1, 2});
  {
    torch::NoGradGuard g;
    auto s = m->flow->normalizer->forward(obs);
    auto rows = noise.view({4, 2});
    auto want = m->edit->apply(s, m->flow->integrate(rows.slice(1, 0, 1), s, 3), rows.slice(1, 1, 2));
    CHECK(torch::allclose(agent.act_from_noise(obs, noise), want));
  }
  CHECK(agent.act_path().kind.empty());
  QAMAgent back(cfg, testing::bandit_ctx());
  CHECK(testing::same_after_round_trip(agent, back, obs, noise));
}

TEST_CASE("QAM-F and QAM-E reach the bandit optimum in a short run", "[agents][qam][bandit]") {
  for (int variant = 0; variant < 2; ++variant) {
    torch::manual_seed(8);
    QAMConfig cfg;
    cfg.flow.hidden = {64, 64}, cfg.critic.hidden = {64, 64};
    if (variant == 0) cfg.fql_alpha = 1.0;
    else cfg.edit.scale = 0.5, cfg.edit.hidden = {64, 64}, cfg.edit.lr = 1e-3, cfg.num_samples = 4;
    cfg.flow.nfe = 5;
    cfg.inv_temp = 10.0;
    cfg.actor_lr = cfg.critic_lr = cfg.bc_lr = 1e-3;
    QAMAgent agent(cfg, testing::bandit_ctx());
    const double err = testing::bandit_error(agent, 800);
    INFO((variant == 0 ? "qam_fql" : "qam_edit") << " |a - 0.6| = " << err);
    CHECK(err < 0.25);  // BC of U[−1, 1]: 0.58
  }
}
