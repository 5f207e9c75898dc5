// The baselines on hand-built batches: each loss term against its formula, the parameters
// that must get no gradient get none, and a short run on the one-step bandit reaches the
// known optimum a* = 0.6 (r = −(a − 0.6)², a ∈ [−1, 1]).
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/actor_critic.h"
#include "agents/dsrl.h"
#include "agents/ewfm.h"
#include "agents/fql.h"
#include "agents/otql.h"
#include "agents/qc.h"
#include "otql/nn/losses.h"
#include "tests/agents/bandit.h"

using namespace otql;

namespace {

ChunkBatch bandit(int64_t B) { return testing::bandit_batch(B); }
AgentContext ctx1() { return testing::bandit_ctx(); }

using testing::bandit_error;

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
  // Distillation on the unclipped one-step output, the Q term on the clipped one (fql.py).
  auto raw = m->actor->forward(torch::cat({s, z}, 1));
  REQUIRE(raw.abs().max().item<double>() > 0);
  CHECK(t.distill.item<double>() == Approx((raw - ode).pow(2).mean().item<double>()));
  CHECK(t.q.item<double>() == Approx(-m->critic->forward(s, raw.clamp(-1, 1)).mean().item<double>()));
  {
    // Where |μ| > 1 the distillation still pulls μ back (the clipped form would give it no gradient).
    torch::NoGradGuard g;
    for (auto& p : m->actor->parameters()) p.mul_(40.0);
  }
  auto big = fql.actor_terms(b, z);
  auto raw_big = m->actor->forward(torch::cat({s, z}, 1));
  REQUIRE(raw_big.abs().max().item<double>() > 1.0);
  CHECK(big.distill.item<double>() == Approx((raw_big - ode).pow(2).mean().item<double>()));
  CHECK(big.distill.item<double>() > (raw_big.clamp(-1, 1) - ode).pow(2).mean().item<double>());
  {
    torch::NoGradGuard g;
    for (auto& p : m->actor->parameters()) p.div_(40.0);
  }
  t = fql.actor_terms(b, z);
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

// One update with τ = 0.5 must leave the target at (1 − τ)·Q̄₀ + τ·Q₀ (the critic before the
// step), not a mix with the updated critic; Q̄₀ is moved away from Q₀ first so the two differ.
template <class A, class M>
void check_ema_from_pre_step_critic(A& agent, M& m) {
  {
    torch::NoGradGuard g;
    for (auto& p : m->target_critic->parameters()) p.add_(0.3);
  }
  std::vector<torch::Tensor> q0, t0;
  for (const auto& p : m->critic->parameters()) q0.push_back(p.detach().clone());
  for (const auto& p : m->target_critic->parameters()) t0.push_back(p.detach().clone());
  agent.update(bandit(32));
  size_t k = 0;
  for (const auto& p : m->target_critic->parameters()) {
    CHECK(torch::allclose(p, 0.5 * t0[k] + 0.5 * q0[k], 1e-6, 1e-6));
    ++k;
  }
  bool critic_moved = false;
  k = 0;
  for (const auto& p : m->critic->parameters()) critic_moved |= !torch::equal(p, q0[k++]);
  CHECK(critic_moved);
}

TEST_CASE("FQL updates as one joint step: Q term and target EMA from the pre-update critic", "[agents][fql]") {
  // The reference (fql.py) differentiates critic + actor loss once: the target moves toward
  // the critic as it was before the step.
  torch::manual_seed(8);
  FQLConfig cfg;
  cfg.flow.hidden = {16}, cfg.actor_hidden = {16}, cfg.critic.hidden = {16};
  cfg.critic.tau = 0.5;
  FQLAgent fql(cfg, ctx1());
  check_ema_from_pre_step_critic(fql, fql.net());
}

TEST_CASE("EWFM weights are min(e^(lambda A), w_max) over their batch mean", "[agents][ewfm]") {
  auto A = torch::tensor({-1.0, 0.0, 0.5, 2.0, 0.1});
  auto w = ewfm_weights(A, 2.0, 10.0);
  auto raw = torch::clamp_max(torch::exp(2.0 * A), 10.0);
  CHECK(torch::allclose(w, raw / raw.mean(), 1e-5, 1e-6));
  CHECK(w.mean().item<double>() == Approx(1.0));
}

TEST_CASE("DSRL: tanh-Gaussian log-density of tanh(u) (no bound term), frozen base flow (DSRL-NA)", "[agents][dsrl]") {
  torch::manual_seed(3);
  DSRLConfig cfg;
  cfg.flow.hidden = {16}, cfg.actor_hidden = {16}, cfg.critic.hidden = {16}, cfg.noise_critic.hidden = {16};
  cfg.noise_bound = 1.5;
  cfg.base_mode = "frozen";
  DSRLAgent dsrl(cfg, ctx1());
  auto& m = dsrl.net();
  // log π̃(w̃|s) = log N(u; μ, σ) − log |d tanh(u)/du|, as qam: the density of w̃ = tanh u, not of
  // w = b·tanh u (which would add −log 1.5 per dimension).
  auto s = torch::zeros({6, 1});
  auto u = torch::linspace(-3, 3, 6).reshape({6, 1});
  auto out = m->actor->forward(s).chunk(2, 1);
  auto mu = out[0], sd = out[1].clamp(-20, 2).exp();
  auto expected = (-0.5 * ((u - mu) / sd).pow(2) - sd.log() - 0.5 * std::log(2 * M_PI)) -
                  torch::log(1 - torch::tanh(u).pow(2));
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

TEST_CASE("DSRL (qam): the BC flow trains every step and decodes through its EMA", "[agents][dsrl]") {
  torch::manual_seed(9);
  DSRLConfig cfg;
  cfg.flow.hidden = {16}, cfg.actor_hidden = {16}, cfg.critic.hidden = {16}, cfg.noise_critic.hidden = {16};
  cfg.critic.tau = 0.25;
  DSRLAgent dsrl(cfg, ctx1());  // base_mode: joint (the default)
  auto& m = dsrl.net();
  REQUIRE(m->target_base);
  std::vector<torch::Tensor> b0;
  for (const auto& p : m->base->parameters()) b0.push_back(p.detach().clone());
  {
    torch::NoGradGuard g;  // a target that differs from the flow
    for (auto& p : m->target_base->parameters()) p.add_(0.1);
  }
  std::vector<torch::Tensor> t0;
  for (const auto& p : m->target_base->parameters()) t0.push_back(p.detach().clone());
  const auto metrics = dsrl.update(bandit(64));
  size_t k = 0;
  bool base_moved = false;
  for (const auto& p : m->base->parameters()) base_moved |= !torch::equal(p, b0[k++]);
  CHECK(base_moved);  // a CFM step on v_θ in the very first update
  k = 0;
  for (const auto& p : m->target_base->parameters()) {  // θ̄ ← (1 − τ) θ̄ + τ θ with the pre-step θ
    CHECK(torch::allclose(p, 0.75 * t0[k] + 0.25 * b0[k], 1e-6, 1e-6));
    ++k;
  }
  const auto bc = std::find_if(metrics.begin(), metrics.end(), [](const auto& kv) { return kv.first == "bc_loss"; });
  REQUIRE(bc != metrics.end());
  CHECK(bc->second > 0);
  // Decoding uses v_θ̄, not v_θ.
  auto s = torch::randn({4, 1}), w = torch::randn({4, 1});
  CHECK(torch::allclose(m->decode(s, w), euler_sample(m->target_base->field, w, s, cfg.flow.nfe, true, 1.0), 1e-5, 1e-6));
  // Each Q_W head distills its own Q_A head: the ensembles must have the same size.
  cfg.noise_critic.num_critics = 3;
  CHECK_THROWS_WITH(DSRLAgent(cfg, ctx1()), Catch::Contains("agent.noise_critic.num_critics"));
}

TEST_CASE("QC moves the target toward the pre-update critic (the reference's joint step)", "[agents][qc]") {
  torch::manual_seed(10);
  QCConfig cfg;
  cfg.flow.hidden = {16}, cfg.critic.hidden = {16};
  cfg.num_samples = 4, cfg.flow.nfe = 2, cfg.critic.tau = 0.5;
  QCAgent qc(cfg, ctx1());
  check_ema_from_pre_step_critic(qc, qc.net());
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
    const double err = bandit_error(agent, 800);  // reference form (unclipped distillation, joint step): 0.201 at 500 steps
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
    cfg.flow.nfe = 5;
    cfg.init_temperature = 0.01;  // from 1.0 the temperature needs thousands of steps to come down
    cfg.bc_lr = cfg.actor_lr = cfg.critic_lr = 1e-3;
    DSRLAgent agent(cfg, ctx1());
    const double err = bandit_error(agent, 1000);
    INFO("dsrl |a - 0.6| = " << err);
    CHECK(err < 0.25);
  }
}

// agent.target_samples: the N of a′ in the TD target (eq. 6) alone; inference keeps num_samples.
template <class Agent, class Config>
double critic_loss_with_target_n(int64_t target_samples) {
  torch::manual_seed(11);
  Config cfg;
  cfg.flow.hidden = {16}, cfg.critic.hidden = {16};
  cfg.num_samples = 4, cfg.flow.nfe = 2, cfg.target_samples = target_samples;
  Agent agent(cfg, ctx1());
  auto b = bandit(32);
  b.bootstrap = torch::ones({32});  // the target must reach Q̄(s′, a′)
  CHECK(agent.act_path().num_samples == 4);
  for (const auto& [key, value] : agent.update(b))
    if (key == "critic_loss") return value;
  FAIL("no critic_loss metric");
  return 0.0;
}

TEST_CASE("agent.target_samples sets the TD target's N apart from inference's", "[agents][qc]") {
  SECTION("qc") {
    CHECK(critic_loss_with_target_n<QCAgent, QCConfig>(0) == critic_loss_with_target_n<QCAgent, QCConfig>(4));
    CHECK(critic_loss_with_target_n<QCAgent, QCConfig>(1) != critic_loss_with_target_n<QCAgent, QCConfig>(4));
  }
  SECTION("otql") {
    CHECK(critic_loss_with_target_n<OTQLAgent, OTQLConfig>(0) == critic_loss_with_target_n<OTQLAgent, OTQLConfig>(4));
    CHECK(critic_loss_with_target_n<OTQLAgent, OTQLConfig>(1) != critic_loss_with_target_n<OTQLAgent, OTQLConfig>(4));
  }
}
