#include "agents/fql.h"

#include "agents/actor_critic.h"
#include "otql/nn/losses.h"
#include "otql/nn/row_blocks.h"

namespace otql {

FQLModelImpl::FQLModelImpl(const AgentContext& ctx, const FQLConfig& cfg)
    : FlowCriticModelImpl(ctx, cfg.flow, cfg.critic) {
  const int64_t D = ctx.horizon * ctx.act_dim;
  MLPOptions mo;
  mo.in = ctx.obs_dim + D, mo.out = D, mo.hidden = cfg.actor_hidden, mo.layer_norm = cfg.actor_layer_norm;
  actor = register_module("actor", MLP(mo));
}

torch::Tensor FQLModelImpl::one_step_raw(const torch::Tensor& s, const torch::Tensor& z) {
  return actor->forward(torch::cat({s, z}, 1));
}

torch::Tensor FQLModelImpl::one_step(const torch::Tensor& s, const torch::Tensor& z) {
  return one_step_raw(s, z).clamp(-1, 1);
}

FQLAgent::FQLAgent(const FQLConfig& cfg, const AgentContext& ctx)
    : cfg_(cfg), model_(ctx, cfg),
      actor_opt_([&] {
        auto p = model_->flow->parameters();
        for (auto& q : model_->actor->parameters()) p.push_back(q);
        return p;
      }(),
                 torch::optim::AdamOptions(cfg.actor_lr)),
      critic_opt_(model_->critic->parameters(), torch::optim::AdamOptions(cfg.critic_lr)) {
  if (!cfg.base_checkpoint.empty()) load_base_flow(model_->flow, cfg.base_checkpoint);
  model_->to(ctx.device);
}

FQLAgent::ActorInputs FQLAgent::actor_inputs(const ChunkBatch& b, const torch::Tensor& z) {
  auto& flow = model_->flow;
  ActorInputs in;
  in.s = flow->normalizer->forward(b.obs);
  in.z = z;
  in.pairs = cfm_pairs(flow, independent_coupling(), b);
  in.target = integrate_noise(flow->field, flow->cfg, z, in.s, cfg_.flow.nfe, true, 1.0, cfg_.fast_sampling);
  in.lam = 1.0;
  if (cfg_.normalize_q_loss) {  // λ = 1 / mean |Q(s, μ)| over the whole batch, not per block
    torch::NoGradGuard g;
    in.lam = 1.0 / model_->critic->forward(in.s, model_->one_step(in.s, z)).mean(0).abs().mean().item<double>();
  }
  return in;
}

// Rows [lo, hi)'s shares of the three batch means (each term's mean over the block × its
// fraction of the batch), so that the blocks sum to the batch's terms.
FQLAgent::ActorTerms FQLAgent::block_terms(const ActorInputs& in, int64_t lo, int64_t hi) {
  auto& flow = model_->flow;
  const double share = double(hi - lo) / double(in.s.size(0)), D = double(flow->chunk_dim);
  auto s = in.s.slice(0, lo, hi), z = in.z.slice(0, lo, hi);
  ActorTerms t;
  t.cfm = pairs_loss(flow, in.pairs, lo, hi) * (share / D);  // per-dimension mean, as the reference
  auto target = in.target.slice(0, lo, hi);
  // As fql agents/fql.py: the distillation on the UNclipped output (its gradient survives
  // where |μ| > 1), the Q term on the clipped one (the action the critic can judge).
  auto mu = model_->one_step_raw(s, z);
  t.distill = (mu - target).pow(2).mean() * share;
  t.q = -in.lam * model_->critic->forward(s, mu.clamp(-1, 1)).mean(0).mean() * share;  // critic frozen by the caller
  t.total = t.cfm + cfg_.alpha * t.distill + t.q;
  return t;
}

FQLAgent::ActorTerms FQLAgent::actor_terms(const ChunkBatch& b, const torch::Tensor& z) {
  auto in = actor_inputs(b, z);
  FrozenParameters frozen(*model_->critic);  // the action gets the gradient, φ does not
  return block_terms(in, 0, in.s.size(0));
}

// The reference takes ONE gradient step of critic + actor loss, so every term sees the
// networks as they were before the update: y from the target critic, the target EMA from the
// pre-step critic, the actor's Q term from the pre-step critic. Two Adams (equal lr, per-
// parameter state) stepped in this order give exactly that update.
Metrics FQLAgent::update(const ChunkBatch& b) {
  auto& flow = model_->flow;
  auto s = flow->normalizer->forward(b.obs);
  auto s_next = flow->normalizer->forward(b.next_obs);
  const int64_t B = s.size(0), D = flow->chunk_dim;

  // 1. Critic target: a′ = clip(μ_ω(s′, z′)), y from the target critic.
  torch::Tensor a_next;
  {
    torch::NoGradGuard g;
    a_next = model_->one_step(s_next, torch::randn({B, D}, s.options()));
  }
  auto y = td_target(model_->target_critic, b, s_next, a_next, cfg_.critic.target_rho(), cfg_.fast_sampling);
  // 2. Target network, from the critic before this step.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  // 3. Actor: flow BC + distillation + Q under the pre-step critic, in row blocks (otql/nn/row_blocks.h).
  auto in = actor_inputs(b, torch::randn({B, D}, s.options()));
  BlockGradients r;
  std::vector<torch::Tensor> params;
  for (auto& g : actor_opt_.param_groups())
    for (auto& p : g.params()) params.push_back(p);
  {
    FrozenParameters frozen(*model_->critic);  // once, outside the blocks
    r = row_block_gradients(B, s.device(), params, [&](int64_t lo, int64_t hi) {
      auto t = block_terms(in, lo, hi);
      return BlockLoss{t.total, torch::stack({t.cfm.detach(), t.distill.detach(), t.q.detach()})};
    });
  }
  check_finite(r.loss, "FQL actor loss");
  apply_gradients(actor_opt_, params, r);
  // 4. Critic step on L_Q with the y of step 1.
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, y, cfg_.fast_gradients);
  m.push_back({"actor_loss", r.loss.item<double>()});
  m.push_back({"bc_flow_loss", r.stats[0].item<double>()});
  m.push_back({"distill_loss", r.stats[1].item<double>()});
  m.push_back({"q_loss", r.stats[2].item<double>()});
  return m;
}

torch::Tensor FQLAgent::act(const torch::Tensor& obs) { return act_from_noise(obs, act_noise(obs, 1, model_->flow->chunk_dim)); }

torch::Tensor FQLAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  torch::NoGradGuard g;
  auto s = model_->flow->normalizer->forward(obs);
  return model_->one_step(s, noise_rows(obs, noise, 1, model_->flow->chunk_dim));
}

ActPath FQLAgent::act_path() {
  ActPath p;
  p.kind = "one_step";
  p.normalizer = model_->flow->normalizer.get();
  p.actor = model_->actor.get();
  return p;
}

}  // namespace otql
