#include "agents/otql.h"

#include "otql/losses.h"

namespace otql {

OTQLModelImpl::OTQLModelImpl(const AgentContext& ctx, const OTQLConfig& cfg) {
  policy = register_module("policy", FlowPolicy(ctx, cfg.flow));
  critic = register_module("critic", CriticEnsemble(ctx.obs_dim, ctx.horizon * ctx.act_dim, cfg.critic));
  target_critic = register_module("target_critic", CriticEnsemble(ctx.obs_dim, ctx.horizon * ctx.act_dim, cfg.critic));
  hard_update(*target_critic, *critic);
}

OTQLAgent::OTQLAgent(const OTQLConfig& cfg, const AgentContext& ctx)
    : cfg_(cfg), ctx_(ctx), model_(ctx, cfg),
      actor_opt_(model_->policy->parameters(), torch::optim::AdamOptions(cfg.actor_lr)),
      critic_opt_(model_->critic->parameters(), torch::optim::AdamOptions(cfg.critic_lr)) {
  if (!cfg.base_checkpoint.empty()) {
    // v_θ starts from the base flow v_θ̄ (a flow_bc checkpoint holds exactly a FlowPolicy).
    torch::serialize::InputArchive in;
    in.load_from(cfg.base_checkpoint);
    model_->policy->load(in);
  }
  model_->to(ctx.device);
}

torch::Tensor OTQLAgent::best_of_n(const torch::Tensor& c, int64_t n) {
  const int64_t B = c.size(0);
  auto cc = n == 1 ? c : c.repeat_interleave(n, 0);
  auto a = model_->policy->sample(cc, cfg_.flow.nfe);
  if (n == 1) return a;
  auto q = model_->critic->forward(cc, a).mean(0).view({B, n});
  auto best = q.argmax(1) + torch::arange(B, q.options().dtype(torch::kLong)) * n;
  return a.index_select(0, best);
}

Metrics OTQLAgent::update(const ChunkBatch& b) {
  auto& policy = model_->policy;
  auto s = policy->normalizer->forward(b.obs);
  auto s_next = policy->normalizer->forward(b.next_obs);

  // 1. Critic update (eq. 6): a′ from the current flow, best of N, pessimistic target.
  torch::Tensor y;
  {
    torch::NoGradGuard g;
    auto a_next = best_of_n(s_next, cfg_.num_samples);
    auto q_next = pessimistic_value(model_->target_critic->forward(s_next, a_next), cfg_.critic.rho);
    y = b.reward + b.discount * b.bootstrap * q_next;
  }
  auto q = model_->critic->forward(s, b.actions);
  auto critic_loss = (q - y.unsqueeze(0)).pow(2).mean(1).sum();
  check_finite(critic_loss, "critic loss");
  critic_opt_.zero_grad();
  critic_loss.backward();
  critic_opt_.step();

  // 2. Advantage A_j = Q(s_j, a_j) − V̂(s_j), V̂ from K_v samples of π_θ.
  torch::Tensor adv;
  double v_mean = 0;
  {
    torch::NoGradGuard g;
    const int64_t B = s.size(0), Kv = cfg_.num_value_samples;
    auto q_data = model_->critic->forward(s, b.actions).mean(0);
    auto s_rep = s.repeat_interleave(Kv, 0);
    auto v_hat = model_->critic->forward(s_rep, policy->sample(s_rep, cfg_.flow.nfe)).mean(0).view({B, Kv}).mean(1);
    adv = q_data - v_hat;
    v_mean = v_hat.mean().item<double>();
  }

  // 3–4. wCOT coupling and the CFM update (uniform weights during the first bc_steps).
  CouplingConfig cc = cfg_.coupling;
  if (steps_ < cfg_.bc_steps) cc.lambda = 0;
  auto m = cfm_step(policy, actor_opt_, cc, b, adv);

  // 5. Target network.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  ++steps_;
  m.insert(m.begin(), {{"critic_loss", critic_loss.item<double>()},
                       {"q_mean", q.mean().item<double>()},
                       {"v_mean", v_mean},
                       {"adv_std", adv.std().item<double>()}});
  return m;
}

torch::Tensor OTQLAgent::act(const torch::Tensor& obs) {
  torch::NoGradGuard g;
  return best_of_n(model_->policy->normalizer->forward(obs), cfg_.num_samples);
}

}  // namespace otql
