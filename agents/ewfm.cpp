#include "agents/ewfm.h"

#include "otql/nn/losses.h"

namespace otql {

EWFMAgent::EWFMAgent(const EWFMConfig& cfg, const AgentContext& ctx)
    : FlowCriticAgent(cfg, ctx, FlowCriticModel(ctx, cfg.flow, cfg.critic), {}, cfg.base_checkpoint) {}

Metrics EWFMAgent::update(const ChunkBatch& b) {
  auto& flow = model_->flow;
  auto s = flow->normalizer->forward(b.obs);
  auto s_next = flow->normalizer->forward(b.next_obs);
  // 1. Critic, as OTQL.
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, flow_td_target(b, s_next), cfg_.fast_gradients);
  // 2–3. Advantage and the energy weights.
  auto [adv, v_mean] = advantage(model_->critic, flow, s, b.actions, cfg_.num_value_samples, cfg_.flow.nfe,
                                   cfg_.fast_sampling);
  auto w = ewfm_weights(adv, cfg_.lambda, cfg_.w_max);
  // 4. Weighted CFM with the independent coupling.
  auto actor = cfm_step(flow, actor_opt_, independent_coupling(), b, {}, w, cfg_.fast_gradients);
  // 5. Target network.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  m.push_back({"v_mean", v_mean});
  m.push_back({"adv_std", adv.std().item<double>()});
  m.push_back(actor.front());
  m.push_back({"weight_max", w.max().item<double>()});
  return m;
}

}  // namespace otql
