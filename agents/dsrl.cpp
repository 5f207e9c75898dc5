#include "agents/dsrl.h"

#include <cmath>

#include "agents/actor_critic.h"
#include "otql/nn/losses.h"
#include "otql/nn/tanh_gaussian.h"

namespace otql {

DSRLModelImpl::DSRLModelImpl(const AgentContext& ctx, const DSRLConfig& cfg)
    : bound(cfg.noise_bound), nfe(cfg.flow.nfe), joint(cfg.base_mode == "joint"), fused(cfg.fast_sampling) {
  if (cfg.noise_critic.num_critics != cfg.critic.num_critics)
    throw std::invalid_argument("agent.noise_critic.num_critics: must equal agent.critic.num_critics (" +
                                std::to_string(cfg.critic.num_critics) + "): each Q_W head distills its Q_A head");
  const int64_t D = ctx.horizon * ctx.act_dim;
  base = register_module("base", FlowPolicy(ctx, cfg.flow));
  if (joint) {
    target_base = register_module("target_base", FlowPolicy(ctx, cfg.flow));
    hard_update(*target_base, *base);
  }
  MLPOptions mo;
  mo.in = ctx.obs_dim, mo.out = 2 * D, mo.hidden = cfg.actor_hidden;
  actor = register_module("actor", MLP(mo));
  q_a = register_module("q_a", CriticEnsemble(ctx.obs_dim, D, cfg.critic));
  target_q_a = register_module("target_q_a", CriticEnsemble(ctx.obs_dim, D, cfg.critic));
  q_w = register_module("q_w", CriticEnsemble(ctx.obs_dim, D, cfg.noise_critic));
  hard_update(*target_q_a, *q_a);
  log_alpha = register_parameter("log_alpha", torch::full({}, std::log(cfg.init_temperature)));
  updates = register_buffer("updates", torch::zeros({}, torch::kLong));
}

torch::Tensor DSRLModelImpl::log_prob(const torch::Tensor& s, const torch::Tensor& u) {
  // The density of w̃ = tanh u, before the scaling w = b·w̃ (qam: no D·log b term, which would
  // shift the entropy the temperature is tuned against).
  return tanh_gaussian_log_prob(actor, s, u);
}

std::pair<torch::Tensor, torch::Tensor> DSRLModelImpl::sample_noise(const torch::Tensor& s) {
  auto w = tanh_gaussian_sample(actor, s);
  return {bound * w.value, w.log_prob};
}

torch::Tensor DSRLModelImpl::noise_from(const torch::Tensor& s, const torch::Tensor& eps) {
  return bound * tanh_gaussian_from_noise(actor, s, eps);
}

torch::Tensor DSRLModelImpl::decode(const torch::Tensor& s, const torch::Tensor& w) {
  auto& flow = joint ? target_base : base;
  return integrate_noise(flow->field, flow->cfg, w, s, nfe, true, 1.0, fused);
}

DSRLAgent::DSRLAgent(const DSRLConfig& cfg, const AgentContext& ctx)
    : cfg_(cfg), model_(ctx, cfg),
      bc_opt_(model_->base->parameters(), torch::optim::AdamOptions(cfg.bc_lr)),
      actor_opt_(model_->actor->parameters(), torch::optim::AdamOptions(cfg.actor_lr)),
      qa_opt_(model_->q_a->parameters(), torch::optim::AdamOptions(cfg.critic_lr)),
      qw_opt_(model_->q_w->parameters(), torch::optim::AdamOptions(cfg.critic_lr)),
      alpha_opt_(std::vector<torch::Tensor>{model_->log_alpha}, torch::optim::AdamOptions(cfg.alpha_lr)) {
  if (!cfg.base_checkpoint.empty()) {
    load_base_flow(model_->base, cfg.base_checkpoint);
    if (model_->joint) hard_update(*model_->target_base, *model_->base);
  }
  model_->to(ctx.device);
}

Metrics DSRLAgent::update(const ChunkBatch& b) {
  auto& base = model_->base;
  // Frozen mode (DSRL-NA): the base flow is pretrained in this run for bc_steps updates.
  if (!model_->joint && cfg_.base_checkpoint.empty() && model_->updates.item<int64_t>() < cfg_.bc_steps) {
    model_->updates += 1;
    auto m = cfm_step(base, bc_opt_, independent_coupling(), b, {}, {}, cfg_.fast_gradients);
    return {{"critic_loss", 0.0}, {"q_mean", 0.0}, {"noise_critic_loss", 0.0}, {"actor_loss", 0.0},
            {"temperature", model_->log_alpha.exp().item<double>()}, {"bc_loss", m.front().second}};
  }
  auto s = base->normalizer->forward(b.obs);
  auto s_next = base->normalizer->forward(b.next_obs);
  const int64_t B = s.size(0), D = base->chunk_dim;

  // 1–2. The two regression targets, from the networks before this update.
  torch::Tensor y, w0, qw_target;
  {
    torch::NoGradGuard g;
    auto a_next = model_->decode(s_next, model_->sample_noise(s_next).first);
    y = td_target(model_->target_q_a, b, s_next, a_next, cfg_.critic.target_rho(), cfg_.fast_sampling);
    w0 = torch::randn({B, D}, s.options());                           // N(0, I), unclipped (qam)
    qw_target = model_->q_a->forward(s, model_->decode(s, w0));      // [K, B]: head k for head k
  }
  // 3. Target networks, from the pre-step Q_A and v_θ.
  ema_update(*model_->target_q_a, *model_->q_a, cfg_.critic.tau);
  if (model_->joint) ema_update(*model_->target_base, *base, cfg_.critic.tau);

  // 4. Actor in noise space (SAC) against the pre-step Q_W, Q_W frozen.
  auto [w, logp] = model_->sample_noise(s);
  const auto alpha = model_->log_alpha.exp().detach();
  torch::Tensor actor_loss;
  {
    FrozenParameters frozen(*model_->q_w);
    actor_loss = (alpha * logp - model_->q_w->forward(s, w).mean(0)).mean();
  }
  check_finite(actor_loss, "DSRL actor loss");
  actor_opt_.zero_grad();
  actor_loss.backward();
  actor_opt_.step();

  // 5. Temperature toward the target entropy: L_α = α·(H_est − H̄), H_est = −mean log π̃.
  const double target_entropy = cfg_.target_entropy_scale * double(D);
  auto alpha_loss = model_->log_alpha.exp() * (-logp.detach().mean() - target_entropy);
  alpha_opt_.zero_grad();
  alpha_loss.backward();
  alpha_opt_.step();

  // 6. Q_W distilled head by head.
  auto qw_loss = (model_->q_w->forward(s, w0) - qw_target).pow(2).mean(1).sum();
  check_finite(qw_loss, "DSRL noise-critic loss");
  qw_opt_.zero_grad();
  qw_loss.backward();
  qw_opt_.step();

  // 7. Q_A on the real chunks.
  auto m = critic_step(model_->q_a, qa_opt_, s, b.actions, y, cfg_.fast_gradients);

  // 8. The BC flow, every step (joint mode), on qam's whole-chunk mask (dsrl.py: valid[..., -1]).
  double bc_loss = 0.0;
  if (model_->joint)
    bc_loss = cfm_step(base, bc_opt_, independent_coupling(), whole_chunk_mask(b), {}, {}, cfg_.fast_gradients).front().second;
  model_->updates += 1;
  m.push_back({"noise_critic_loss", qw_loss.item<double>()});
  m.push_back({"actor_loss", actor_loss.item<double>()});
  m.push_back({"temperature", alpha.item<double>()});
  m.push_back({"bc_loss", bc_loss});
  return m;
}

// ε is drawn before the actor's forward (sample_noise draws it after): no other draw lies
// between, so the random stream is the same.
torch::Tensor DSRLAgent::act(const torch::Tensor& obs) { return act_from_noise(obs, act_noise(obs, 1, model_->base->chunk_dim)); }

torch::Tensor DSRLAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  torch::NoGradGuard g;
  auto s = model_->base->normalizer->forward(obs);
  return model_->decode(s, model_->noise_from(s, noise_rows(obs, noise, 1, model_->base->chunk_dim)));
}

ActPath DSRLAgent::act_path() {
  auto& flow = model_->joint ? model_->target_base : model_->base;  // as decode()
  ActPath p;
  p.kind = "noise_flow";
  p.normalizer = model_->base->normalizer.get();
  p.field = flow->field.get();
  p.nfe = model_->nfe, p.clip = true, p.clip_value = 1.0;  // decode() always clips to [−1, 1]
  p.actor = model_->actor.get();
  p.noise_bound = model_->bound;
  return p;
}

}  // namespace otql
