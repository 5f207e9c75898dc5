#include "agents/qc.h"

#include "agents/actor_critic.h"

namespace otql {

QCModelImpl::QCModelImpl(const AgentContext& ctx, const QCConfig& cfg) {
  const int64_t D = ctx.horizon * ctx.act_dim;
  flow = register_module("flow", FlowPolicy(ctx, cfg.flow));
  critic = register_module("critic", CriticEnsemble(ctx.obs_dim, D, cfg.critic));
  target_critic = register_module("target_critic", CriticEnsemble(ctx.obs_dim, D, cfg.critic));
  hard_update(*target_critic, *critic);
}

QCAgent::QCAgent(const QCConfig& cfg, const AgentContext& ctx)
    : cfg_(cfg), model_(ctx, cfg),
      actor_opt_(model_->flow->parameters(), torch::optim::AdamOptions(cfg.actor_lr)),
      critic_opt_(model_->critic->parameters(), torch::optim::AdamOptions(cfg.critic_lr)) {
  model_->to(ctx.device);
}

Metrics QCAgent::update(const ChunkBatch& b) {
  auto& flow = model_->flow;
  auto s = flow->normalizer->forward(b.obs);
  auto s_next = flow->normalizer->forward(b.next_obs);
  // 1. Critic: a′ picked by the online critic, valued by the target critic.
  auto a_next = best_of_n(flow, model_->critic, s_next, cfg_.num_samples, cfg_.flow.nfe);
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions,
                       td_target(model_->target_critic, b, s_next, a_next, cfg_.critic.rho));
  // 2. Actor: behaviour cloning of the chunks only.
  auto actor = cfm_step(flow, actor_opt_, independent_coupling(), b);
  // 3. Target network.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  m.push_back(actor.front());
  return m;
}

torch::Tensor QCAgent::act(const torch::Tensor& obs) {
  auto& flow = model_->flow;
  return best_of_n(flow, model_->critic, flow->normalizer->forward(obs), cfg_.num_samples, cfg_.flow.nfe);
}

}  // namespace otql
