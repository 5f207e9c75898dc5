#include "agents/rebrac.h"

#include "otql/nn/losses.h"

namespace otql {

ReBRACModelImpl::ReBRACModelImpl(const AgentContext& ctx, const ReBRACConfig& cfg) {
  const int64_t D = ctx.horizon * ctx.act_dim;
  chunk_dim = D;
  normalizer = register_module("normalizer", ObsNormalizer(ctx));
  MLPOptions mo;
  mo.in = ctx.obs_dim, mo.out = D, mo.hidden = cfg.actor_hidden, mo.layer_norm = cfg.actor_layer_norm;
  actor = register_module("actor", MLP(mo));
  target_actor = register_module("target_actor", MLP(mo));
  {
    torch::NoGradGuard g;
    auto params = actor->parameters();
    params[params.size() - 2].mul_(cfg.actor_fc_scale);  // the output layer's weight and bias
    params[params.size() - 1].mul_(cfg.actor_fc_scale);
  }
  hard_update(*target_actor, *actor);
  critic = register_module("critic", CriticEnsemble(ctx.obs_dim, D, cfg.critic));
  target_critic = register_module("target_critic", CriticEnsemble(ctx.obs_dim, D, cfg.critic));
  hard_update(*target_critic, *critic);
  for (auto* m : {static_cast<torch::nn::Module*>(target_actor.get()), static_cast<torch::nn::Module*>(target_critic.get())})
    for (auto& p : m->parameters()) p.requires_grad_(false);
  updates = register_buffer("updates", torch::zeros({}, torch::kLong));
}

torch::Tensor ReBRACModelImpl::pi(const torch::Tensor& s) { return torch::tanh(actor->forward(s)); }

torch::Tensor ReBRACModelImpl::target_pi(const torch::Tensor& s) {
  torch::NoGradGuard g;
  return torch::tanh(target_actor->forward(s));
}

ReBRACAgent::ReBRACAgent(const ReBRACConfig& cfg, const AgentContext& ctx)
    : cfg_(cfg), model_(ctx, cfg), actor_opt_(model_->actor->parameters(), torch::optim::AdamOptions(cfg.actor_lr)),
      critic_opt_(model_->critic->parameters(), torch::optim::AdamOptions(cfg.critic_lr)) {
  model_->to(ctx.device);
}

torch::Tensor ReBRACAgent::noisy(const torch::Tensor& a, const torch::Tensor& eps) const {
  return (a + (eps * cfg_.actor_noise).clamp(-cfg_.actor_noise_clip, cfg_.actor_noise_clip)).clamp(-1, 1);
}

torch::Tensor ReBRACAgent::actor_loss(const ChunkBatch& b, const torch::Tensor& s) {
  auto a = model_->pi(s);
  torch::Tensor q;
  {
    FrozenParameters frozen(*model_->critic);
    q = pessimistic_value(model_->critic->forward(s, a), cfg_.critic.target_rho());
  }
  // qam divides by mean|q| as is; the floor keeps λ finite while the critic (its output layer
  // zero at start here) is still exactly 0.
  const double lam = 1.0 / std::max(q.abs().mean().item<double>(), 1e-8);
  auto chunk_valid = b.valid.select(1, b.valid.size(1) - 1);
  auto bc = ((a - b.actions).pow(2).sum(1) * chunk_valid).mean();
  return -(lam * q).mean() + cfg_.alpha_actor * bc;
}

Metrics ReBRACAgent::update(const ChunkBatch& b) {
  auto s = model_->normalizer->forward(b.obs);
  auto s_next = model_->normalizer->forward(b.next_obs);
  // 1. Critic: a′ from the target actor with clipped noise.
  torch::Tensor a_next;
  {
    torch::NoGradGuard g;
    auto mu = model_->target_pi(s_next);
    a_next = noisy(mu, torch::randn_like(mu));
  }
  auto y = td_target(model_->target_critic, b, s_next, a_next, cfg_.critic.target_rho(), false);
  // 2. Actor on the critic from before this step (qam: one joint step).
  actor_opt_.zero_grad();
  auto loss = actor_loss(b, s);
  check_finite(loss, "ReBRAC actor loss");
  loss.backward();
  actor_opt_.step();
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, y, cfg_.fast_gradients);
  // 3. Targets every actor_freq steps.
  model_->updates += 1;
  if (model_->updates.item<int64_t>() % cfg_.actor_freq == 0) {
    ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
    ema_update(*model_->target_actor, *model_->actor, cfg_.critic.tau);
  }
  m.push_back({"actor_loss", loss.item<double>()});
  return m;
}

torch::Tensor ReBRACAgent::act(const torch::Tensor& obs) {
  return act_from_noise(obs, act_noise(obs, 1, model_->chunk_dim));
}

torch::Tensor ReBRACAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  torch::NoGradGuard g;
  auto mu = model_->pi(model_->normalizer->forward(obs));
  return noisy(mu, noise_rows(obs, noise, 1, mu.size(1)));
}

}  // namespace otql
