#include "agents/sac.h"

#include <cmath>

#include "otql/nn/losses.h"
#include "otql/nn/tanh_gaussian.h"

namespace otql {

SACModelImpl::SACModelImpl(const AgentContext& ctx, const SACConfig& cfg) : chunk_dim(ctx.horizon * ctx.act_dim) {
  normalizer = register_module("normalizer", ObsNormalizer(ctx));
  MLPOptions mo;
  mo.in = ctx.obs_dim, mo.out = 2 * chunk_dim, mo.hidden = cfg.actor_hidden;
  actor = register_module("actor", MLP(mo));
  {  // The mean and log σ heads: variance scaling (scale, fan_avg, uniform) per head, zero bias.
    torch::NoGradGuard g;
    auto params = actor->parameters();
    auto& w = params[params.size() - 2];
    const double fan_avg = 0.5 * double(w.size(1) + chunk_dim);
    w.uniform_(-std::sqrt(3 * cfg.actor_fc_scale / fan_avg), std::sqrt(3 * cfg.actor_fc_scale / fan_avg));
    params[params.size() - 1].zero_();
  }
  critic = register_module("critic", CriticEnsemble(ctx.obs_dim, chunk_dim, cfg.critic));
  target_critic = register_module("target_critic", CriticEnsemble(ctx.obs_dim, chunk_dim, cfg.critic));
  hard_update(*target_critic, *critic);
  for (auto& p : target_critic->parameters()) p.requires_grad_(false);
  log_alpha = register_parameter("log_alpha", torch::zeros({}));  // α = 1 (LogParam)
}

SACAgent::SACAgent(const SACConfig& cfg, const AgentContext& ctx)
    : cfg_(cfg), model_(ctx, cfg), target_entropy_(-cfg.target_entropy_multiplier * double(ctx.horizon * ctx.act_dim)),
      actor_opt_(model_->actor->parameters(), torch::optim::AdamOptions(cfg.lr)),
      critic_opt_(model_->critic->parameters(), torch::optim::AdamOptions(cfg.lr)),
      alpha_opt_(std::vector<torch::Tensor>{model_->log_alpha}, torch::optim::AdamOptions(cfg.lr)) {
  model_->to(ctx.device);
}

torch::Tensor SACAgent::aggregate(const torch::Tensor& q) const { return cfg_.min_q ? std::get<0>(q.min(0)) : q.mean(0); }

Metrics SACAgent::update(const ChunkBatch& b) {
  auto& m = *model_;
  auto s = m.normalizer->forward(b.obs);
  auto s_next = m.normalizer->forward(b.next_obs);
  const auto alpha = m.log_alpha.exp().detach();
  // 1. The target, from the actor and α before this update.
  torch::Tensor y;
  {
    torch::NoGradGuard g;
    auto next = tanh_gaussian_sample(m.actor, s_next, cfg_.log_std_min);
    auto q_next = aggregate(m.target_critic->forward(s_next, next.value));
    y = b.reward + b.discount * b.bootstrap * (q_next - alpha * next.log_prob);
  }
  // 2-3. Actor and temperature against the critic before its step.
  auto a = tanh_gaussian_sample(m.actor, s.detach(), cfg_.log_std_min);
  torch::Tensor actor_loss;
  {
    FrozenParameters frozen(*m.critic);
    actor_loss = (alpha * a.log_prob - aggregate(m.critic->forward(s.detach(), a.value))).mean();
  }
  check_finite(actor_loss, "SAC actor loss");
  actor_opt_.zero_grad();
  actor_loss.backward();
  actor_opt_.step();
  const auto entropy = -a.log_prob.detach().mean();
  auto alpha_loss = m.log_alpha.exp() * (entropy - target_entropy_);
  alpha_opt_.zero_grad();
  alpha_loss.backward();
  alpha_opt_.step();
  auto metrics = critic_step(m.critic, critic_opt_, s, b.actions, y);
  // 4. Target.
  ema_update(*m.target_critic, *m.critic, cfg_.critic.tau);
  metrics.push_back({"actor_loss", actor_loss.item<double>()});
  metrics.push_back({"entropy", entropy.item<double>()});
  metrics.push_back({"alpha", alpha.item<double>()});
  return metrics;
}

torch::Tensor SACAgent::act(const torch::Tensor& obs) { return act_from_noise(obs, act_noise(obs, 1, model_->chunk_dim)); }

torch::Tensor SACAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  torch::NoGradGuard g;
  const auto eps = noise_rows(obs, noise, 1, model_->chunk_dim);
  auto s = model_->normalizer->forward(obs);
  if (evaluating_) return torch::tanh(tanh_gaussian_params(model_->actor, s, cfg_.log_std_min).first);
  return tanh_gaussian_from_noise(model_->actor, s, eps, cfg_.log_std_min).clamp(-1, 1);
}

}  // namespace otql
