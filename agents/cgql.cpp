#include "agents/cgql.h"

#include "otql/nn/losses.h"

namespace otql {

CGQLModelImpl::CGQLModelImpl(const AgentContext& ctx, const CGQLConfig& cfg)
    : FlowCriticModelImpl(ctx, cfg.flow, cfg.critic) {
  target_flow = register_module("target_flow", FlowPolicy(ctx, cfg.flow));
  hard_update(*target_flow, *flow);
  for (auto& p : target_flow->parameters()) p.requires_grad_(false);
}

CGQLAgent::CGQLAgent(const CGQLConfig& cfg, const AgentContext& ctx) : FlowCriticAgent(cfg, ctx, CGQLModel(ctx, cfg)) {}

torch::Tensor CGQLAgent::sample(const torch::Tensor& s, const torch::Tensor& z, int64_t n, bool raw) {
  const auto c = (n == 1 ? s : s.repeat_interleave(n, 0)).detach();
  auto& field = (cfg_.target_guidance ? model_->target_flow : model_->flow)->field;
  auto& critic = model_->critic;
  const int64_t T = cfg_.flow.nfe;
  torch::Tensor x = z.detach();
  for (int64_t i = 0; i < T; ++i) {
    const double t = double(i) / double(T);
    torch::Tensor v;
    {
      torch::NoGradGuard g;
      v = field->forward(torch::full({x.size(0)}, t, x.options()), x, c);
    }
    if (cfg_.inv_temp > 0 && i > 0) {
      torch::AutoGradMode grad_on(true);
      auto xg = x.detach().requires_grad_(true);
      auto score = torch::autograd::grad({critic->forward(c, xg).mean(0).sum()}, {xg})[0];
      v = v + (score * ((1 - t) * cfg_.inv_temp) + x) * (cfg_.guidance_coef / t);
    }
    x = (x + v / double(T)).detach();
  }
  if (raw) return x;
  return pick_best(critic, c, x.clamp(-1, 1), n);
}

Metrics CGQLAgent::update(const ChunkBatch& b) {
  auto& flow = model_->flow;
  auto s = flow->normalizer->forward(b.obs);
  auto s_next = flow->normalizer->forward(b.next_obs);
  const int64_t n = cfg_.target_n(), B = s.size(0), D = flow->chunk_dim;
  // 1. Critic, a′ guided by the critic before its step.
  const auto a_next = sample(s_next, torch::randn({B * n, D}, s.options()), n);
  auto y = td_target(model_->target_critic, b, s_next, a_next, cfg_.critic.target_rho(), cfg_.fast_sampling);
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, y, cfg_.fast_gradients);
  // 2. The BC flow.
  auto bc = cfm_step(flow, actor_opt_, independent_coupling(), whole_chunk_mask(b), {}, {}, cfg_.fast_gradients);
  // 3. Targets.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  ema_update(*model_->target_flow, *flow, cfg_.critic.tau);
  m.push_back(bc.front());
  return m;
}

torch::Tensor CGQLAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  const int64_t n = cfg_.num_samples;
  const auto z = noise_rows(obs, noise, n, model_->flow->chunk_dim);
  return sample(model_->flow->normalizer->forward(obs), z, n).detach();
}

}  // namespace otql
