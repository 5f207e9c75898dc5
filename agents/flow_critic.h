// What the Q-learning agents with a chunked flow actor share (otql, qc, ewfm, fql): the
// networks (flow v_θ, critic ensemble Q, its EMA target Q̄), the two Adam optimizers, the
// config keys they all have, and best-of-N inference. Each agent keeps only its own update.
#pragma once

#include <string>
#include <vector>

#include "agents/actor_critic.h"
#include "otql/nn/mlp.h"

namespace otql {

// The keys every flow + critic agent has; an agent's config derives from it and calls
// visit_flow_critic() where its own keys begin.
struct FlowCriticConfig {
  FlowConfig flow;         // flow.nfe: Euler steps at inference and for a′
  CriticConfig critic;
  int64_t num_samples = 1;  // N: best-of-N at inference, and for a′ unless target_samples is set (1 = the flow's sample)
  // N for a′ in the TD target alone (0: num_samples). Apart because the two pull apart: on
  // puzzle-3x3 OTQL learns more from the best of 32 in its target yet acts best with 5 (README).
  int64_t target_samples = 0;
  int64_t target_n() const { return target_samples > 0 ? target_samples : num_samples; }
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;
  // Training's no-grad sampling (a′, V̂ samples) through the fused CPU forward (agents/actor_critic.h).
  bool fast_sampling = true;
  // The critic's and the CFM loss's gradients through the fused CPU backward (otql/nn/fast_backward.h).
  bool fast_gradients = true;

  explicit FlowCriticConfig(int64_t nfe = 10, int64_t n = 1) {
    flow.nfe = nfe;
    flow.clip = true;
    num_samples = n;
  }
  template <class V>
  void visit_flow_critic(V& v) {
    v.section("flow", flow);
    v.section("critic", critic);
    v("num_samples", num_samples, at_least(1));
    v("target_samples", target_samples, at_least(0));
    v("actor_lr", actor_lr, positive());
    v("critic_lr", critic_lr, positive());
    v("fast_sampling", fast_sampling);
    v("fast_gradients", fast_gradients);
  }
};

// flow + critic + target critic, registered under the names the agents' checkpoints use
// (`flow_name`: "policy" for otql, "flow" for the baselines). Q̄ starts as a copy of Q.
class FlowCriticModelImpl : public torch::nn::Module {
 public:
  FlowCriticModelImpl(const AgentContext& ctx, const FlowConfig& flow_cfg, const CriticConfig& critic_cfg,
                      const std::string& flow_name = "flow");
  FlowPolicy flow{nullptr};
  CriticEnsemble critic{nullptr}, target_critic{nullptr};
};
TORCH_MODULE(FlowCriticModel);

// The same plus a state-value network V(s) (an MLP with LayerNorm, as qam's value nets: IFQL,
// FAWAC), registered as "value".
class FlowValueModelImpl : public FlowCriticModelImpl {
 public:
  FlowValueModelImpl(const AgentContext& ctx, const FlowConfig& flow_cfg, const CriticConfig& critic_cfg,
                     const std::vector<int64_t>& value_hidden);
  torch::Tensor v(const torch::Tensor& s);  // V(s) [B], s normalized
  MLP value{nullptr};
};
TORCH_MODULE(FlowValueModel);

// The Agent plumbing of those agents: config, model, an actor and a critic optimizer, the
// checkpoint hooks, and best-of-N inference (override act() for anything else).
template <class Config, class Model>
class FlowCriticAgent : public Agent {
 public:
  torch::Tensor act(const torch::Tensor& obs) override;
  torch::Tensor act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) override;
  ActPath act_path() override;
  int64_t nfe_per_chunk() const override { return cfg_.flow.nfe * cfg_.num_samples; }
  torch::nn::Module& model() override { return *model_; }
  std::vector<torch::optim::Optimizer*> optimizers() override { return {&actor_opt_, &critic_opt_}; }
  Model& net() { return model_; }

 protected:
  // The actor optimizer covers `actor_params` (the flow's parameters when empty). The base
  // flow is loaded from `base_checkpoint` when one is named, then the model moves to the device.
  FlowCriticAgent(const Config& cfg, const AgentContext& ctx, Model model,
                  std::vector<torch::Tensor> actor_params = {}, const std::string& base_checkpoint = "");
  // The chunked pessimistic TD target y (eq. 6) with a′ the best of target_n() samples of the
  // acting flow at s′ (normalized), ranked by the online critic, valued by the target critic.
  torch::Tensor flow_td_target(const ChunkBatch& b, const torch::Tensor& s_next);
  Config cfg_;
  Model model_;
  torch::optim::Adam actor_opt_, critic_opt_;
};

template <class Config, class Model>
torch::Tensor FlowCriticAgent<Config, Model>::flow_td_target(const ChunkBatch& b, const torch::Tensor& s_next) {
  auto a_next = best_of_n(model_->flow, model_->critic, s_next, cfg_.target_n(), cfg_.flow.nfe, cfg_.fast_sampling);
  return td_target(model_->target_critic, b, s_next, a_next, cfg_.critic.target_rho(), cfg_.fast_sampling);
}

template <class Config, class Model>
FlowCriticAgent<Config, Model>::FlowCriticAgent(const Config& cfg, const AgentContext& ctx, Model model,
                                                std::vector<torch::Tensor> actor_params,
                                                const std::string& base_checkpoint)
    : cfg_(cfg), model_(std::move(model)),
      actor_opt_(actor_params.empty() ? model_->flow->parameters() : actor_params,
                 torch::optim::AdamOptions(cfg.actor_lr)),
      critic_opt_(model_->critic->parameters(), torch::optim::AdamOptions(cfg.critic_lr)) {
  // v_θ starts from the base flow v_θ̄ (a flow_bc checkpoint holds exactly a FlowPolicy).
  if (!base_checkpoint.empty()) load_base_flow(model_->flow, base_checkpoint);
  model_->to(ctx.device);
}

template <class Config, class Model>
torch::Tensor FlowCriticAgent<Config, Model>::act(const torch::Tensor& obs) {
  return act_from_noise(obs, act_noise(obs, cfg_.num_samples, model_->flow->chunk_dim));
}

template <class Config, class Model>
torch::Tensor FlowCriticAgent<Config, Model>::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  auto& flow = model_->flow;
  const auto z = noise_rows(obs, noise, cfg_.num_samples, flow->chunk_dim);
  return best_of_n_from(flow, model_->critic, flow->normalizer->forward(obs), z, cfg_.num_samples, cfg_.flow.nfe,
                        cfg_.fast_sampling);
}

template <class Config, class Model>
ActPath FlowCriticAgent<Config, Model>::act_path() {
  auto& flow = model_->flow;
  ActPath p;
  p.kind = "flow";
  p.normalizer = flow->normalizer.get();
  p.field = flow->field.get();
  p.nfe = cfg_.flow.nfe, p.clip = flow->cfg.clip, p.clip_value = flow->cfg.clip_value;
  p.num_samples = cfg_.num_samples;
  if (cfg_.num_samples > 1) p.critic = model_->critic.get();
  return p;
}

}  // namespace otql
