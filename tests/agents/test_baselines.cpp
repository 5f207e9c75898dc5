// The baselines on hand-built batches: each loss term against its formula, the parameters
// that must get no gradient get none, and a short run on the one-step bandit reaches the
// known optimum a* = 0.6 (r = −(a − 0.6)², a ∈ [−1, 1]).
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/actor_critic.h"
#include "agents/dsrl.h"
#include "agents/ewfm.h"
#include "agents/fql.h"
#include "agents/qc.h"
#include "otql/nn/losses.h"
#include "tests/agents/bandit.h"

using namespace otql;

namespace {

ChunkBatch bandit(int64_t B) { return testing::bandit_batch(B); }
AgentContext ctx1() { return testing::bandit_ctx(); }

// Mean |a − 0.6| of the agent's actions after `steps` updates on bandit batches.
double bandit_error(Agent& agent, int steps) {
  for (int k = 0; k < steps; ++k) agent.update(bandit(256));
  return (agent.act(torch::zeros({1000, 1})) - 0.6).abs().mean().item<double>();
}

bool no_grad(torch::nn::Module& m) {
  for (const auto& p : m.parameters())
    if (p.grad().defined() && p.grad().abs().sum().item<double>() != 0) return false;
  return true;
}

bool has_grad(torch::nn::Module& m) { return !no_grad(m); }

}  // namespace

TEST_CASE("best of N returns the candidate with the highest mean Q", "[agents]") {
  torch::manual_seed(1);
  AgentContext ctx;
  ctx.obs_dim = 3, ctx.act_dim = 2, ctx.horizon = 2;
  FlowConfig fc;
  fc.hidden = {16};
  FlowPolicy policy(ctx, fc);
  CriticConfig cc;
  cc.hidden = {16};
  CriticEnsemble critic(3, 4, cc);
  auto c = torch::randn({5, 3});
  torch::manual_seed(7);
  auto best = best_of_n(policy, critic, c, 6, 2);
  torch::manual_seed(7);  // the same candidates, ranked by hand
  auto cand = policy->sample(c.repeat_interleave(6, 0), 2).detach();
  auto q = critic->forward(c.repeat_interleave(6, 0), cand).mean(0).view({5, 6}).detach();
  for (int64_t i = 0; i < 5; ++i) {
    const int64_t j = q[i].argmax().item<int64_t>();
    CHECK(torch::equal(best[i], cand[i * 6 + j]));
    CHECK(q[i][j].item<float>() == q[i].max().item<float>());
  }
}

TEST_CASE("frozen parameters pass gradient to inputs only", "[agents]") {
  CriticConfig cc;
  cc.hidden = {8};
  CriticEnsemble critic(1, 2, cc);
  auto a = torch::randn({4, 2}, torch::requires_grad());
  {
    FrozenParameters frozen(*critic);
    critic->forward(torch::zeros({4, 1}), a).sum().backward();
  }
  CHECK(a.grad().abs().sum().item<double>() > 0);
  CHECK(no_grad(*critic));
  for (const auto& p : critic->parameters()) CHECK(p.requires_grad());  // restored
}

TEST_CASE("FQL: each actor term matches its formula, stop-gradients hold", "[agents][fql]") {
  torch::manual_seed(2);
  FQLConfig cfg;
  cfg.flow.hidden = {16}, cfg.actor_hidden = {16}, cfg.critic.hidden = {16};
  cfg.flow.nfe = 4, cfg.alpha = 3.0;
  FQLAgent fql(cfg, ctx1());
  auto& m = fql.net();
  auto b = bandit(32);
  auto z = torch::randn({32, 1});
  auto t = fql.actor_terms(b, z);
  auto s = m->flow->normalizer->forward(b.obs);
  auto ode = euler_sample(m->flow->field, z, s, 4, true, 1.0).detach();
  auto mu = (m->actor->forward(torch::cat({s, z}, 1))).clamp(-1, 1);
  CHECK(t.distill.item<double>() == Approx((mu - ode).pow(2).mean().item<double>()));
  CHECK(t.q.item<double>() == Approx(-m->critic->forward(s, mu).mean().item<double>()));
  CHECK(t.total.item<double>() == Approx((t.cfm + 3.0 * t.distill + t.q).item<double>()));
  // The distillation target is detached: its gradient reaches μ_ω, not v_θ.
  m->zero_grad();
  t.distill.backward({}, true);
  CHECK(has_grad(*m->actor));
  CHECK(no_grad(*m->flow));
  // The Q term moves the action only, never the critic.
  m->zero_grad();
  t.total.backward();
  CHECK(no_grad(*m->critic));
  CHECK(has_grad(*m->flow));  // through L_CFM
  CHECK(fql.nfe_per_chunk() == 1);
}

TEST_CASE("EWFM weights are min(e^(lambda A), w_max) over their batch mean", "[agents][ewfm]") {
  auto A = torch::tensor({-1.0, 0.0, 0.5, 2.0, 0.1});
  auto w = ewfm_weights(A, 2.0, 10.0);
  auto raw = torch::clamp_max(torch::exp(2.0 * A), 10.0);
  CHECK(torch::allclose(w, raw / raw.mean(), 1e-5, 1e-6));
  CHECK(w.mean().item<double>() == Approx(1.0));
}

TEST_CASE("DSRL: tanh-Gaussian log-density, frozen base flow, noise critic target", "[agents][dsrl]") {
  torch::manual_seed(3);
  DSRLConfig cfg;
  cfg.flow.hidden = {16}, cfg.actor_hidden = {16}, cfg.critic.hidden = {16}, cfg.noise_critic.hidden = {16};
  cfg.noise_bound = 1.5;
  DSRLAgent dsrl(cfg, ctx1());
  auto& m = dsrl.net();
  // log π(w|s) = log N(u; μ, σ) − log |d(b·tanh u)/du|
  auto s = torch::zeros({6, 1});
  auto u = torch::linspace(-3, 3, 6).reshape({6, 1});
  auto out = m->actor->forward(s).chunk(2, 1);
  auto mu = out[0], sd = out[1].clamp(-5, 2).exp();
  auto expected = (-0.5 * ((u - mu) / sd).pow(2) - sd.log() - 0.5 * std::log(2 * M_PI)) -
                  torch::log(1.5 * (1 - torch::tanh(u).pow(2)));
  CHECK(torch::allclose(m->log_prob(s, u), expected.squeeze(1), 1e-4, 1e-4));
  // The base flow is frozen: an update changes neither its parameters nor gives them gradient.
  std::vector<torch::Tensor> before;
  for (const auto& p : m->base->parameters()) before.push_back(p.detach().clone());
  dsrl.update(bandit(64));
  size_t k = 0;
  for (const auto& p : m->base->parameters()) CHECK(torch::equal(p, before[k++]));
  CHECK(no_grad(*m->base));
  CHECK(has_grad(*m->actor));
  CHECK(dsrl.nfe_per_chunk() == 10);
}

TEST_CASE("every baseline reaches the bandit optimum in a short run", "[agents][bandit]") {
  // BC of U[−1, 1] has E|a − 0.6| ≈ 0.58; each agent must get well below it.
  SECTION("fql") {
    torch::manual_seed(4);
    FQLConfig cfg;
    cfg.flow.hidden = {64, 64}, cfg.actor_hidden = {64, 64}, cfg.critic.hidden = {64, 64};
    cfg.alpha = 0.3;
    cfg.actor_lr = cfg.critic_lr = 1e-3;
    FQLAgent agent(cfg, ctx1());
    const double err = bandit_error(agent, 500);
    INFO("fql |a - 0.6| = " << err);
    CHECK(err < 0.2);
  }
  SECTION("qc") {
    torch::manual_seed(5);
    QCConfig cfg;
    cfg.flow.hidden = {64, 64}, cfg.critic.hidden = {64, 64};
    cfg.num_samples = 8, cfg.flow.nfe = 3;
    cfg.actor_lr = cfg.critic_lr = 1e-3;
    QCAgent agent(cfg, ctx1());
    const double err = bandit_error(agent, 500);
    INFO("qc |a - 0.6| = " << err);
    CHECK(err < 0.25);
  }
  SECTION("ewfm") {
    torch::manual_seed(6);
    EWFMConfig cfg;
    cfg.flow.hidden = {64, 64}, cfg.critic.hidden = {64, 64};
    cfg.lambda = 10.0, cfg.flow.nfe = 5;
    cfg.actor_lr = cfg.critic_lr = 1e-3;
    EWFMAgent agent(cfg, ctx1());
    const double err = bandit_error(agent, 600);
    INFO("ewfm |a - 0.6| = " << err);
    CHECK(err < 0.35);
  }
  SECTION("dsrl") {
    torch::manual_seed(7);
    DSRLConfig cfg;
    cfg.flow.hidden = {64, 64}, cfg.actor_hidden = {64, 64}, cfg.critic.hidden = {64, 64};
    cfg.noise_critic.hidden = {64, 64};
    cfg.flow.nfe = 5, cfg.bc_steps = 400;
    cfg.init_temperature = 0.01;  // from 1.0 the temperature needs thousands of steps to come down
    cfg.bc_lr = cfg.actor_lr = cfg.critic_lr = 1e-3;
    DSRLAgent agent(cfg, ctx1());
    const double err = bandit_error(agent, 1000);
    INFO("dsrl |a - 0.6| = " << err);
    CHECK(err < 0.25);
  }
}
