#include "agents/fedit.h"

#include "otql/nn/losses.h"

namespace otql {

FEditModelImpl::FEditModelImpl(const AgentContext& ctx, const FEditConfig& cfg)
    : FlowCriticModelImpl(ctx, cfg.flow, cfg.critic) {
  edit = register_module("edit", EditPolicy(ctx.obs_dim, flow->chunk_dim, cfg.edit));
}

FEditAgent::FEditAgent(const FEditConfig& cfg, const AgentContext& ctx)
    : FlowCriticAgent(cfg, ctx, FEditModel(ctx, cfg)),
      edit_opt_(model_->edit->parameters(), torch::optim::AdamOptions(cfg.edit.lr)) {}

torch::Tensor FEditAgent::sample(const torch::Tensor& s, const torch::Tensor& z, const torch::Tensor& eps, int64_t n) {
  torch::NoGradGuard g;
  auto& flow = model_->flow;
  const auto c = n == 1 ? s : s.repeat_interleave(n, 0);
  auto a = integrate_noise(flow->field, flow->cfg, z, c, cfg_.flow.nfe, true, 1.0, cfg_.fast_sampling);
  return pick_best(model_->critic, c, model_->edit->apply(c, a, eps), n);
}

Metrics FEditAgent::update(const ChunkBatch& b) {
  auto& flow = model_->flow;
  auto s = flow->normalizer->forward(b.obs);
  auto s_next = flow->normalizer->forward(b.next_obs);
  const int64_t B = s.size(0), D = flow->chunk_dim, n = cfg_.target_n();
  // 1. Critic, a′ from the flow and the edit policy before this update.
  torch::Tensor y;
  {
    auto z = torch::randn({B * n, D}, s.options()), eps = torch::randn({B * n, D}, s.options());
    y = td_target(model_->target_critic, b, s_next, sample(s_next, z, eps, n), cfg_.critic.target_rho(),
                  cfg_.fast_sampling);
  }
  // 3. The edit policy and its temperature against the critic before its step (one optimizer:
  // the terms touch disjoint parameters), at base actions from the flow before its step.
  const auto a = integrate_noise(flow->field, flow->cfg, torch::randn({B, D}, s.options()), s, cfg_.flow.nfe, true,
                                 1.0, cfg_.fast_sampling);
  auto e = model_->edit->losses(model_->critic, s.detach(), a);
  check_finite(e.total, "FEdit edit-policy loss");
  edit_opt_.zero_grad();
  e.total.backward();
  edit_opt_.step();
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, y, cfg_.fast_gradients);
  // 2. The BC flow.
  auto bc = cfm_step(flow, actor_opt_, independent_coupling(), whole_chunk_mask(b), {}, {}, cfg_.fast_gradients);
  // 4. Target.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  m.push_back(bc.front());
  m.push_back({"edit_q_loss", e.q.item<double>()});
  m.push_back({"edit_entropy", e.entropy_estimate});
  m.push_back({"edit_alpha", model_->edit->log_alpha.exp().item<double>()});
  return m;
}

torch::Tensor FEditAgent::act(const torch::Tensor& obs) {
  return act_from_noise(obs, act_noise(obs, cfg_.num_samples, 2 * model_->flow->chunk_dim));
}

torch::Tensor FEditAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  const int64_t D = model_->flow->chunk_dim, n = cfg_.num_samples;
  const auto rows = noise_rows(obs, noise, n, 2 * D);
  return sample(model_->flow->normalizer->forward(obs), rows.slice(1, 0, D), rows.slice(1, D, 2 * D), n);
}

}  // namespace otql
