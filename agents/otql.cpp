#include "agents/otql.h"

#include "otql/nn/losses.h"
#include "otql/core/profile.h"

namespace otql {

OTQLModelImpl::OTQLModelImpl(const AgentContext& ctx, const OTQLConfig& cfg)
    : FlowCriticModelImpl(ctx, cfg.flow, cfg.critic, "policy") {
  updates = register_buffer("updates", torch::zeros({}, torch::kLong));  // saved: resumes keep bc_steps
}

// v_θ starts from the base flow v_θ̄ when agent.base_checkpoint names one.
OTQLAgent::OTQLAgent(const OTQLConfig& cfg, const AgentContext& ctx)
    : FlowCriticAgent(cfg, ctx, OTQLModel(ctx, cfg), {}, cfg.base_checkpoint) {}

Metrics OTQLAgent::update(const ChunkBatch& b) {
  auto& policy = model_->flow;
  auto s = policy->normalizer->forward(b.obs);
  auto s_next = policy->normalizer->forward(b.next_obs);

  // 1. Critic update (eq. 6): a′ from the current flow, best of N (agent.target_samples), pessimistic target (10).
  auto y = flow_td_target(b, s_next);
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, y, cfg_.fast_gradients);

  // 2. Advantage A_j = Q(s_j, a_j) − V̂(s_j), V̂ from K_v samples of π_θ (the text's V̂(s_t)).
  auto [adv, v_mean] = advantage(model_->critic, policy, s, b.actions, cfg_.num_value_samples, cfg_.flow.nfe,
                                   cfg_.fast_sampling);

  // 3–4. wCOT coupling (eqs. 3–7) and the CFM update (eq. 1); uniform weights (plain
  // OT-CFM) during the first bc_steps updates.
  // 5. Target network: its EMA needs neither, so it runs beside the (serial) coupling, on the
  // second core when there is one.
  CouplingConfig cc = cfg_.coupling;
  auto& updates = model_->updates;
  if (updates.item<int64_t>() < cfg_.bc_steps) cc.lambda = 0;
  const auto target_ema = [&] {
    ScopedPhase phase("target_ema");  // timed only where it runs on the calling thread
    ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  };
  auto actor = cfm_step(policy, actor_opt_, cc, b, adv, {}, cfg_.fast_gradients, target_ema);
  updates += 1;
  m.push_back({"v_mean", v_mean});
  m.push_back({"adv_std", adv.std().item<double>()});
  m.insert(m.end(), actor.begin(), actor.end());
  return m;
}

// Backward ≈ 2× forward (gradients of inputs and of weights), so a training pass is 3×.
Metrics OTQLAgent::update_macs(int64_t B) const {
  const double f = double(model_->flow->field->macs_per_sample());
  const double c = double(model_->critic->macs_per_sample());
  const double N = double(cfg_.target_n()), nfe = double(cfg_.flow.nfe), kv = double(cfg_.num_value_samples);
  const double rank = N > 1 ? B * N * c : 0.0;
  return {{"target", B * N * nfe * f + rank + B * c},
          {"critic_update", 3.0 * B * c},
          {"advantage", B * c + B * kv * nfe * f + B * kv * c},
          {"flow_update", 3.0 * B * f}};
}

FastIsa OTQLAgent::fast_isa() const {
  const auto& name = cfg_.fast_isa;
  const FastIsa isa = name == "avx512" ? FastIsa::avx512
                      : name == "avx2" ? FastIsa::avx2
                      : name == "generic" ? FastIsa::generic
                                          : best_fast_isa();
  if (!fast_isa_supported(isa))
    throw std::invalid_argument("agent.fast_isa: this CPU cannot run '" + name + "' (best here: " +
                                fast_isa_name(best_fast_isa()) + ")");
  return isa;
}

torch::Tensor OTQLAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  // Inference: best of N samples of v_θ ranked by Q.
  torch::NoGradGuard g;
  auto c = model_->flow->normalizer->forward(obs);
  const auto z = noise_rows(obs, noise, cfg_.num_samples, model_->flow->chunk_dim);
  if (cfg_.fast_inference && obs.device().is_cpu() && model_->flow->field->is_mlp() &&
      (cfg_.fast_max_rows == 0 || c.size(0) * cfg_.num_samples <= cfg_.fast_max_rows)) {
    const int64_t version = model_->updates.item<int64_t>();
    if (!fast_ || fast_version_ != version) {  // the networks changed since the snapshot
      fast_ = std::make_unique<FastBestOfN>(*model_->flow->field, cfg_.flow.activation, *model_->critic,
                                            cfg_.critic.activation, cfg_.critic.layer_norm, cfg_.flow.nfe,
                                            cfg_.flow.clip, cfg_.flow.clip_value, fast_isa());
      fast_version_ = version;
    }
    return fast_->sample_from(c, z, cfg_.num_samples);
  }
  return best_of_n_from(model_->flow, model_->critic, c, z, cfg_.num_samples, cfg_.flow.nfe);
}

}  // namespace otql
