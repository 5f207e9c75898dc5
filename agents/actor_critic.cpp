#include "agents/actor_critic.h"

#include "otql/losses.h"
#include "otql/profile.h"

namespace otql {

torch::Tensor td_target(CriticEnsemble& target, const ChunkBatch& b, const torch::Tensor& s_next,
                        const torch::Tensor& a_next, double rho) {
  ScopedPhase phase("target");
  torch::NoGradGuard g;
  auto q_next = pessimistic_value(target->forward(s_next, a_next), rho);
  return b.reward + b.discount * b.bootstrap * q_next;
}

Metrics critic_step(CriticEnsemble& critic, torch::optim::Optimizer& opt, const torch::Tensor& s,
                    const torch::Tensor& actions, const torch::Tensor& y) {
  ScopedPhase phase("critic_update");
  auto q = critic->forward(s, actions);
  auto loss = (q - y.unsqueeze(0)).pow(2).mean(1).sum();
  check_finite(loss, "critic loss");
  opt.zero_grad();
  loss.backward();
  opt.step();
  return {{"critic_loss", loss.item<double>()}, {"q_mean", q.mean().item<double>()}};
}

torch::Tensor best_of_n(FlowPolicy& policy, CriticEnsemble& critic, const torch::Tensor& c, int64_t n, int64_t nfe) {
  ScopedPhase phase("target");  // flow sampling + ranking (also at inference)
  torch::NoGradGuard g;
  const int64_t B = c.size(0);
  auto cc = n == 1 ? c : c.repeat_interleave(n, 0);
  auto a = policy->sample(cc, nfe);
  if (n == 1) return a;
  auto q = critic->forward(cc, a).mean(0).view({B, n});
  auto best = q.argmax(1) + torch::arange(B, q.options().dtype(torch::kLong)) * n;
  return a.index_select(0, best);
}

std::pair<torch::Tensor, double> advantage(CriticEnsemble& critic, FlowPolicy& policy, const torch::Tensor& s,
                                           const torch::Tensor& actions, int64_t kv, int64_t nfe) {
  ScopedPhase phase("advantage");
  torch::NoGradGuard g;
  const int64_t B = s.size(0);
  auto q_data = critic->forward(s, actions).mean(0);
  auto s_rep = s.repeat_interleave(kv, 0);
  auto v_hat = critic->forward(s_rep, policy->sample(s_rep, nfe)).mean(0).view({B, kv}).mean(1);
  return {q_data - v_hat, v_hat.mean().item<double>()};
}

CouplingConfig independent_coupling() {
  CouplingConfig c;
  c.kind = "independent";
  return c;
}

FrozenParameters::FrozenParameters(torch::nn::Module& m) {
  for (auto& p : m.parameters())
    if (p.requires_grad()) params_.push_back(p), p.requires_grad_(false);
}

FrozenParameters::~FrozenParameters() {
  for (auto& p : params_) p.requires_grad_(true);
}

}  // namespace otql
