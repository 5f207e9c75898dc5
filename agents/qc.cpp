#include "agents/qc.h"

namespace otql {

QCAgent::QCAgent(const QCConfig& cfg, const AgentContext& ctx)
    : FlowCriticAgent(cfg, ctx, FlowCriticModel(ctx, cfg.flow, cfg.critic), {}, cfg.base_checkpoint) {}

Metrics QCAgent::update(const ChunkBatch& b) {
  auto& flow = model_->flow;
  auto s = flow->normalizer->forward(b.obs);
  auto s_next = flow->normalizer->forward(b.next_obs);
  // 1. Target: a′ picked by the online critic, valued by the target critic.
  auto y = flow_td_target(b, s_next);
  // 2. Target network, from the critic before this step (the reference's joint step).
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  // 3. Critic step.
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, y, cfg_.fast_gradients);
  // 4. Actor: behaviour cloning of the chunks only.
  auto actor = cfm_step(flow, actor_opt_, independent_coupling(), b, {}, {}, cfg_.fast_gradients);
  m.push_back(actor.front());
  return m;
}

}  // namespace otql
