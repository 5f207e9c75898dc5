#include "agents/ifql.h"

#include "otql/nn/losses.h"

namespace otql {

IFQLAgent::IFQLAgent(const IFQLConfig& cfg, const AgentContext& ctx)
    : FlowCriticAgent(cfg, ctx, FlowValueModel(ctx, cfg.flow, cfg.critic, cfg.value_hidden)),
      value_opt_(model_->value->parameters(), torch::optim::AdamOptions(cfg.value_lr)) {}

torch::Tensor IFQLAgent::expectile_loss(const torch::Tensor& q, const torch::Tensor& v, double kappa) {
  auto u = q - v;
  auto w = torch::where(u >= 0, torch::full_like(u, kappa), torch::full_like(u, 1 - kappa));
  return (w * u.pow(2)).mean();
}

Metrics IFQLAgent::update(const ChunkBatch& b) {
  auto& flow = model_->flow;
  auto s = flow->normalizer->forward(b.obs);
  auto s_next = flow->normalizer->forward(b.next_obs);
  // 2. Critic toward R + γ^h·m·V(s′), V from before this update.
  torch::Tensor y;
  {
    torch::NoGradGuard g;
    y = b.reward + b.discount * b.bootstrap * model_->v(s_next);
  }
  // 1. Value: the expectile of the target critic's pessimistic value of the data chunks.
  torch::Tensor q;
  {
    torch::NoGradGuard g;
    q = pessimistic_value(model_->target_critic->forward(s, b.actions), cfg_.critic.target_rho());
  }
  value_opt_.zero_grad();
  auto v_loss = expectile_loss(q, model_->v(s), cfg_.kappa);
  check_finite(v_loss, "IFQL value loss");
  v_loss.backward();
  value_opt_.step();
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, y, cfg_.fast_gradients);
  // 3. BC flow (qam's whole-chunk mask).
  auto actor = cfm_step(flow, actor_opt_, independent_coupling(), whole_chunk_mask(b), {}, {}, cfg_.fast_gradients);
  // 4. Target.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  m.push_back(actor.front());
  m.push_back({"value_loss", v_loss.item<double>()});
  m.push_back({"v_mean", q.mean().item<double>()});
  return m;
}

torch::Tensor IFQLAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  torch::NoGradGuard g;
  auto& flow = model_->flow;
  const int64_t n = cfg_.num_samples, B = obs.size(0);
  const auto z = noise_rows(obs, noise, n, flow->chunk_dim);
  auto s = flow->normalizer->forward(obs);
  auto s_rep = n == 1 ? s : s.repeat_interleave(n, 0);
  auto a = integrate_noise(flow->field, flow->cfg, z, s_rep, cfg_.flow.nfe, flow->cfg.clip, flow->cfg.clip_value,
                           cfg_.fast_sampling);
  if (n == 1) return a;
  auto q = std::get<0>(model_->critic->forward(s_rep, a).min(0)).view({B, n});
  auto best = q.argmax(1) + torch::arange(B, q.options().dtype(torch::kLong)) * n;
  return a.index_select(0, best);
}

}  // namespace otql
