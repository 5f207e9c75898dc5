#include "agents/qsm.h"

#include <cmath>

#include "otql/nn/losses.h"

namespace otql {

std::vector<double> diffusion_betas(const std::string& schedule, int64_t T) {
  std::vector<double> b(static_cast<size_t>(T));
  if (schedule == "linear") {  // linspace(1e-4, 2e-2, T)
    for (int64_t i = 0; i < T; ++i) b[size_t(i)] = T == 1 ? 1e-4 : 1e-4 + (2e-2 - 1e-4) * double(i) / double(T - 1);
  } else if (schedule == "cosine") {  // Nichol & Dhariwal, s = 0.008, clipped to [0, 0.999]
    const double s = 0.008;
    const auto ac = [&](int64_t i) {
      const double c = std::cos((double(i) / double(T) + s) / (1 + s) * M_PI * 0.5);
      return c * c;
    };
    for (int64_t i = 0; i < T; ++i) b[size_t(i)] = std::clamp(1 - ac(i + 1) / ac(i), 0.0, 0.999);
  } else if (schedule == "vp") {  // α_t = exp(−b_min/T − ½(b_max − b_min)(2t − 1)/T²), b_min 0.1, b_max 10
    for (int64_t t = 1; t <= T; ++t)
      b[size_t(t - 1)] = 1 - std::exp(-0.1 / double(T) - 0.5 * (10.0 - 0.1) * double(2 * t - 1) / double(T * T));
  } else {
    throw std::invalid_argument("agent.beta_schedule: '" + schedule + "' is not one of vp, linear, cosine");
  }
  return b;
}

DDPMNetImpl::DDPMNetImpl(int64_t obs_dim, int64_t chunk_dim, const QSMConfig& cfg) {
  kernel = register_parameter("kernel", torch::randn({cfg.time_dim / 2, 1}) * 0.2);  // normal(0.2)
  MLPOptions c;
  c.in = cfg.time_dim, c.out = cfg.actor_hidden.back(), c.activation = "mish";
  c.hidden.assign(cfg.actor_hidden.begin(), cfg.actor_hidden.end() - 1);  // activate_final False
  cond = register_module("cond", MLP(c));
  MLPOptions r;
  r.in = chunk_dim + obs_dim + c.out, r.out = chunk_dim, r.hidden = cfg.actor_hidden, r.activation = "mish";
  r.layer_norm = cfg.actor_layer_norm;
  reverse = register_module("reverse", MLP(r));
}

torch::Tensor DDPMNetImpl::forward(const torch::Tensor& s, const torch::Tensor& x, const torch::Tensor& t) {
  auto f = 2 * M_PI * t.matmul(kernel.t());
  auto c = cond->forward(torch::cat({torch::cos(f), torch::sin(f)}, 1));
  return reverse->forward(torch::cat({x, s, c}, 1));
}

QSMModelImpl::QSMModelImpl(const AgentContext& ctx, const QSMConfig& cfg) : chunk_dim(ctx.horizon * ctx.act_dim) {
  normalizer = register_module("normalizer", ObsNormalizer(ctx));
  actor = register_module("actor", DDPMNet(ctx.obs_dim, chunk_dim, cfg));
  critic = register_module("critic", CriticEnsemble(ctx.obs_dim, chunk_dim, cfg.critic));
  target_critic = register_module("target_critic", CriticEnsemble(ctx.obs_dim, chunk_dim, cfg.critic));
  hard_update(*target_critic, *critic);
  for (auto& p : target_critic->parameters()) p.requires_grad_(false);
}

QSMAgent::QSMAgent(const QSMConfig& cfg, const AgentContext& ctx)
    : cfg_(cfg), model_(ctx, cfg),
      actor_opt_(model_->actor->parameters(), torch::optim::AdamOptions(cfg.actor_lr)),
      critic_opt_(model_->critic->parameters(), torch::optim::AdamOptions(cfg.critic_lr)) {
  const auto b = diffusion_betas(cfg.beta_schedule, cfg.diffusion_steps);
  beta_ = {0.0};  // β_0 = 0: ᾱ_0 = 1
  beta_.insert(beta_.end(), b.begin(), b.end());
  double prod = 1;
  for (double beta : beta_) {
    alpha_.push_back(1 - beta);
    prod *= 1 - beta;
    alpha_hat_.push_back(prod);
  }
  model_->to(ctx.device);
}

torch::Tensor QSMAgent::sample(const torch::Tensor& s, const torch::Tensor& x_T, const torch::Tensor& z) {
  torch::NoGradGuard g;
  const int64_t T = cfg_.diffusion_steps;
  auto x = x_T;
  for (int64_t k = 0; k < T; ++k) {
    const int64_t t = T - k;
    const double ah = alpha_hat_[size_t(t)], ah_prev = alpha_hat_[size_t(t - 1)];
    auto eps = model_->actor->forward(s, x, torch::full({x.size(0), 1}, double(t), x.options()));
    auto x0 = (x - std::sqrt(1 - ah) * eps) / std::sqrt(ah);
    if (cfg_.clip_sampler_before) {
      x0 = x0.clamp(-1, 1);
      x = (std::sqrt(ah_prev) * beta_[size_t(t)] * x0 + std::sqrt(alpha_[size_t(t)]) * (1 - ah_prev) * x) / (1 - ah);
    } else {
      x = x0;
    }
    if (t > 1) x = x + std::sqrt(beta_[size_t(t)]) * z[k];
    if (cfg_.clip_sampler_after) x = x.clamp(-1, 1);
  }
  return x;
}

QSMAgent::ActorTerms QSMAgent::actor_terms(const ChunkBatch& b, const torch::Tensor& s, const torch::Tensor& t,
                                           const torch::Tensor& eps) {
  const auto ah = torch::tensor(alpha_hat_, s.options()).index_select(0, t).unsqueeze(1);
  const auto x_t = ah.sqrt() * b.actions + (1 - ah).sqrt() * eps;
  const auto valid = whole_chunk_mask(b).valid.select(1, 0);  // valid[..., -1]
  auto eps_hat = model_->actor->forward(s, x_t, t.to(s.scalar_type()).unsqueeze(1));
  torch::Tensor grad;
  {
    torch::AutoGradMode on(true);
    auto& critic = cfg_.target_critic_grad ? model_->target_critic : model_->critic;
    auto xg = x_t.detach().requires_grad_(true);
    grad = torch::autograd::grad({critic->forward(s.detach(), xg).mean(0).sum()}, {xg})[0].detach();
  }
  ActorTerms out;
  out.bc = ((eps - eps_hat).pow(2).mean(1) * valid).mean();
  if (cfg_.actor_loss == "qsm")
    out.actor = ((-cfg_.inv_temp * grad - eps_hat).pow(2).mean(1) * valid).mean();
  else
    out.actor = (((1 - ah).sqrt() * grad * eps_hat).mean(1) * valid).mean();
  out.total = cfg_.alpha * out.bc + out.actor;
  return out;
}

Metrics QSMAgent::update(const ChunkBatch& b) {
  auto s = model_->normalizer->forward(b.obs);
  auto s_next = model_->normalizer->forward(b.next_obs);
  const int64_t T = cfg_.diffusion_steps, B = s.size(0), D = model_->chunk_dim;
  // 1. The critic's target, from the actor before its step.
  auto x_T = torch::randn({B, D}, s.options());
  auto z = torch::randn({std::max<int64_t>(T - 1, 1), B, D}, s.options());
  auto y = td_target(model_->target_critic, b, s_next, sample(s_next, x_T, z), cfg_.critic.target_rho(),
                     cfg_.fast_sampling);
  // 2. The actor, against the critic before its step.
  auto t = torch::randint(1, T + 1, {B}, s.options().dtype(torch::kLong));
  auto terms = actor_terms(b, s, t, torch::randn({B, D}, s.options()));
  check_finite(terms.total, "QSM actor loss");
  actor_opt_.zero_grad();
  terms.total.backward();
  if (cfg_.grad_clip > 0) torch::nn::utils::clip_grad_norm_(model_->actor->parameters(), cfg_.grad_clip);
  actor_opt_.step();
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, y, cfg_.fast_gradients);
  // 3. Target.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  m.push_back({"actor_loss", terms.actor.item<double>()});
  m.push_back({"bc_loss", terms.bc.item<double>()});
  return m;
}

torch::Tensor QSMAgent::act(const torch::Tensor& obs) {
  return act_from_noise(obs, act_noise(obs, 1, cfg_.diffusion_steps * model_->chunk_dim));
}

torch::Tensor QSMAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  const int64_t T = cfg_.diffusion_steps, D = model_->chunk_dim, E = obs.size(0);
  const auto rows = noise_rows(obs, noise, 1, T * D);
  auto z = rows.slice(1, D, T * D).reshape({E, std::max<int64_t>(T - 1, 0), D}).transpose(0, 1);
  return sample(model_->normalizer->forward(obs), rows.slice(1, 0, D), T > 1 ? z : torch::zeros({1, E, D}, obs.options()));
}

}  // namespace otql
