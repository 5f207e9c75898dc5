#include "agents/ewfm.h"

#include "agents/actor_critic.h"
#include "otql/nn/losses.h"

namespace otql {

EWFMModelImpl::EWFMModelImpl(const AgentContext& ctx, const EWFMConfig& cfg) {
  const int64_t D = ctx.horizon * ctx.act_dim;
  flow = register_module("flow", FlowPolicy(ctx, cfg.flow));
  critic = register_module("critic", CriticEnsemble(ctx.obs_dim, D, cfg.critic));
  target_critic = register_module("target_critic", CriticEnsemble(ctx.obs_dim, D, cfg.critic));
  hard_update(*target_critic, *critic);
}

EWFMAgent::EWFMAgent(const EWFMConfig& cfg, const AgentContext& ctx)
    : cfg_(cfg), model_(ctx, cfg),
      actor_opt_(model_->flow->parameters(), torch::optim::AdamOptions(cfg.actor_lr)),
      critic_opt_(model_->critic->parameters(), torch::optim::AdamOptions(cfg.critic_lr)) {
  if (!cfg.base_checkpoint.empty()) load_base_flow(model_->flow, cfg.base_checkpoint);
  model_->to(ctx.device);
}

Metrics EWFMAgent::update(const ChunkBatch& b) {
  auto& flow = model_->flow;
  auto s = flow->normalizer->forward(b.obs);
  auto s_next = flow->normalizer->forward(b.next_obs);
  // 1. Critic, as OTQL.
  auto a_next = best_of_n(flow, model_->critic, s_next, cfg_.num_samples, cfg_.flow.nfe);
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions,
                       td_target(model_->target_critic, b, s_next, a_next, cfg_.critic.rho));
  // 2–3. Advantage and the energy weights.
  auto [adv, v_mean] = advantage(model_->critic, flow, s, b.actions, cfg_.num_value_samples, cfg_.flow.nfe);
  auto w = ewfm_weights(adv, cfg_.lambda, cfg_.w_max);
  // 4. Weighted CFM with the independent coupling.
  auto actor = cfm_step(flow, actor_opt_, independent_coupling(), b, {}, w);
  // 5. Target network.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  m.push_back({"v_mean", v_mean});
  m.push_back({"adv_std", adv.std().item<double>()});
  m.push_back(actor.front());
  m.push_back({"weight_max", w.max().item<double>()});
  return m;
}

torch::Tensor EWFMAgent::act(const torch::Tensor& obs) {
  auto& flow = model_->flow;
  return best_of_n(flow, model_->critic, flow->normalizer->forward(obs), cfg_.num_samples, cfg_.flow.nfe);
}

}  // namespace otql
