// QAM (agents/qam.h) against its equations computed here independently: the memoryless
// forward rollout, the adjoint's start (−inv_temp ∇Q by central differences), the lean adjoint
// ODE with the base drift's Jacobian by central differences, the adjoint-matching loss; the
// checkpoint round trip; and the one-step bandit.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <cmath>
#include <sstream>

#include "agents/qam.h"
#include "tests/agents/bandit.h"

using namespace otql;

namespace {

QAMConfig tiny_cfg() {
  QAMConfig cfg;
  cfg.flow.hidden = {16, 16}, cfg.critic.hidden = {16, 16};
  cfg.flow.nfe = 3;
  cfg.inv_temp = 0.7;
  return cfg;
}

AgentContext ctx2() {  // two-dimensional chunks so that the Jacobians are not scalars
  AgentContext ctx;
  ctx.obs_dim = 3, ctx.act_dim = 2, ctx.horizon = 1;
  return ctx;
}

torch::Tensor vel(VectorField& f, const torch::Tensor& s, const torch::Tensor& x, double t) {
  torch::NoGradGuard g;
  return f->forward(torch::full({x.size(0)}, t, x.options()), x, s);
}

}  // namespace

TEST_CASE("QAM: forward rollout, adjoint and loss match their equations", "[agents][qam]") {
  torch::manual_seed(3);
  auto cfg = tiny_cfg();
  QAMAgent agent(cfg, ctx2());
  auto& m = agent.net();
  // Make the target critic differ from the online one and v_β from the fine flow.
  {
    torch::NoGradGuard g;
    for (auto& p : m->target_critic->parameters()) p.add_(torch::randn_like(p) * 0.3);
  }
  const int64_t B = 4, D = 2, T = 3;
  const double h = 1.0 / T;
  torch::Tensor s = torch::randn({B, 3}).to(torch::kDouble), x0 = torch::randn({B, D}).to(torch::kDouble),
                eps = torch::randn({T - 1, B, D}).to(torch::kDouble);
  m->to(torch::kDouble);
  const auto a = agent.adjoint(s, x0, eps);
  auto& fine = m->flow->field;
  auto& base = m->target_bc_flow->field;
  // The forward rollout.
  std::vector<torch::Tensor> xs{x0};
  auto x = x0;
  for (int64_t i = 0; i < T; ++i) {
    const double t = i * h, sig = std::sqrt(2 * (1 - t + h) / (t + h));
    CHECK(QAMAgent::sigma(t, T) == Approx(sig));
    x = i < T - 1 ? x + h * (2 * vel(fine, s, x, t) - x / (t + h)) + std::sqrt(h) * sig * eps[i] : x + h * vel(base, s, x, t);
    xs.push_back(x);
  }
  CHECK(torch::allclose(a.x_final, x, 1e-9, 1e-9));
  for (int64_t i = 0; i < T; ++i) CHECK(torch::allclose(a.xs.slice(0, i * B, (i + 1) * B), xs[size_t(i)], 1e-9, 1e-9));
  // ã_T = −inv_temp ∇_a mean_k Q̄(s, clip(a)) by central differences (x_T inside [−1, 1] or not:
  // the clip's derivative is 0 outside).
  const double e = 1e-6;
  const auto qbar = [&](const torch::Tensor& act) {
    torch::NoGradGuard g;
    return m->target_critic->forward(s, act.clamp(-1, 1)).mean(0);
  };
  auto adj = torch::zeros({B, D}, torch::kDouble);
  for (int64_t d = 0; d < D; ++d) {
    auto up = x.clone(), dn = x.clone();
    up.select(1, d).add_(e), dn.select(1, d).add_(-e);
    adj.select(1, d).copy_(-cfg.inv_temp * (qbar(up) - qbar(dn)) / (2 * e));
  }
  // Backward: ã_i = ã_{i+1} + h·J_b(x_i)ᵀ ã_{i+1}, J_b by central differences per row.
  std::vector<torch::Tensor> adjs(static_cast<size_t>(T));
  for (int64_t i = T - 1; i >= 0; --i) {
    const double t = i * h;
    const auto drift = [&](const torch::Tensor& xi) { return 2 * vel(base, s, xi, t + h) - xi / (t + h); };
    auto jt_adj = torch::zeros({B, D}, torch::kDouble);
    for (int64_t d = 0; d < D; ++d) {  // column d of J: ∂b/∂x_d; (Jᵀã)_d = Σ_k ã_k ∂b_k/∂x_d
      auto up = xs[size_t(i)].clone(), dn = xs[size_t(i)].clone();
      up.select(1, d).add_(e), dn.select(1, d).add_(-e);
      auto col = (drift(up) - drift(dn)) / (2 * e);
      jt_adj.select(1, d).copy_((col * adj).sum(1));
    }
    adj = adj + h * jt_adj;
    adjs[size_t(i)] = adj;
  }
  for (int64_t i = 0; i < T; ++i)
    CHECK(torch::allclose(a.adj.slice(0, i * B, (i + 1) * B), adjs[size_t(i)], 1e-5, 1e-7));
  // The loss: mean_b Σ_i Σ_d ((v_f − v_β)·2/σ_i + σ_i·ã_i)².
  double loss = 0;
  for (int64_t i = 0; i < T; ++i) {
    const double t = i * h, sig = QAMAgent::sigma(t, T);
    auto r = (vel(fine, s, xs[size_t(i)], t) - vel(base, s, xs[size_t(i)], t)) * (2 / sig) + sig * adjs[size_t(i)];
    loss += r.pow(2).sum().item<double>() / B;
  }
  CHECK(agent.adjoint_loss(s, a).item<double>() == Approx(loss).epsilon(1e-6));
  // Only the fine flow gets the loss's gradient.
  m->zero_grad();
  agent.adjoint_loss(s, a).backward();
  double fine_grad = 0, other = 0;
  for (auto& p : m->flow->parameters()) fine_grad += p.grad().defined() ? p.grad().abs().sum().item<double>() : 0;
  for (auto* mod : {static_cast<torch::nn::Module*>(m->bc_flow.get()), static_cast<torch::nn::Module*>(m->critic.get()),
                    static_cast<torch::nn::Module*>(m->target_critic.get())})
    for (auto& p : mod->parameters()) other += p.grad().defined() ? p.grad().abs().sum().item<double>() : 0;
  CHECK(fine_grad > 0);
  CHECK(other == 0);
}

TEST_CASE("QAM: an update moves the EMA targets and survives a checkpoint round trip", "[agents][qam]") {
  torch::manual_seed(5);
  auto cfg = tiny_cfg();
  QAMAgent agent(cfg, testing::bandit_ctx());
  const auto before = agent.net()->target_bc_flow->parameters()[0].clone();
  const auto metrics = agent.update(testing::bandit_batch(32));
  bool has_actor = false;
  for (const auto& [k, v] : metrics) {
    CHECK(std::isfinite(v));
    has_actor |= k == "actor_loss";
  }
  CHECK(has_actor);
  CHECK(!torch::equal(before, agent.net()->target_bc_flow->parameters()[0]));
  std::stringstream buf;
  torch::serialize::OutputArchive out;
  agent.model().save(out);
  out.save_to(buf);
  QAMAgent back(cfg, testing::bandit_ctx());
  torch::serialize::InputArchive in;
  in.load_from(buf);
  back.model().load(in);
  auto obs = torch::zeros({5, 1});
  auto noise = torch::randn({5, 1, 1});
  CHECK(torch::allclose(agent.act_from_noise(obs, noise), back.act_from_noise(obs, noise)));
}

TEST_CASE("QAM reaches the bandit optimum in a short run", "[agents][qam][bandit]") {
  torch::manual_seed(8);
  QAMConfig cfg;
  cfg.flow.hidden = {64, 64}, cfg.critic.hidden = {64, 64};
  cfg.flow.nfe = 5;
  cfg.inv_temp = 10.0;
  cfg.actor_lr = cfg.critic_lr = cfg.bc_lr = 1e-3;
  QAMAgent agent(cfg, testing::bandit_ctx());
  const double err = testing::bandit_error(agent, 800);
  INFO("qam |a - 0.6| = " << err);
  CHECK(err < 0.25);  // BC of U[−1, 1]: 0.58; measured 0.11
}
