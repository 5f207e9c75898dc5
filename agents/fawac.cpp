#include "agents/fawac.h"

#include "otql/nn/losses.h"

namespace otql {

FAWACAgent::FAWACAgent(const FAWACConfig& cfg, const AgentContext& ctx)
    : FlowCriticAgent(cfg, ctx, FlowValueModel(ctx, cfg.flow, cfg.critic, cfg.value_hidden)),
      value_opt_(model_->value->parameters(), torch::optim::AdamOptions(cfg.value_lr)) {}

torch::Tensor FAWACAgent::weights(const torch::Tensor& s, const torch::Tensor& actions) {
  torch::NoGradGuard g;
  auto adv = model_->critic->forward(s, actions).mean(0) - model_->v(s);
  return torch::clamp_max(torch::exp(cfg_.inv_temp * adv), cfg_.w_max);
}

Metrics FAWACAgent::update(const ChunkBatch& b) {
  auto& flow = model_->flow;
  auto s = flow->normalizer->forward(b.obs);
  auto s_next = flow->normalizer->forward(b.next_obs);
  const auto wb = whole_chunk_mask(b);
  const auto chunk_valid = wb.valid.select(1, 0);  // valid[..., -1]
  // 3's weights from the networks before this update.
  const auto w = weights(s, b.actions);
  // 1. Critic.
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, flow_td_target(b, s_next), cfg_.fast_gradients);
  // 2. Value toward every target head on the data.
  torch::Tensor q_target;
  {
    torch::NoGradGuard g;
    q_target = model_->target_critic->forward(s, b.actions);  // [K, B]
  }
  value_opt_.zero_grad();
  auto v_loss = ((q_target - model_->v(s).unsqueeze(0)).pow(2) * chunk_valid.unsqueeze(0)).mean();
  check_finite(v_loss, "FAWAC value loss");
  v_loss.backward();
  value_opt_.step();
  // 3. Advantage-weighted CFM.
  auto actor = cfm_step(flow, actor_opt_, independent_coupling(), wb, {}, w, cfg_.fast_gradients);
  // 4. Target.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  m.push_back(actor.front());
  m.push_back({"value_loss", v_loss.item<double>()});
  m.push_back({"weight_mean", w.mean().item<double>()});
  m.push_back({"weight_max", w.max().item<double>()});
  return m;
}

}  // namespace otql
