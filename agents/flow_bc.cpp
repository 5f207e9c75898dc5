#include "agents/flow_bc.h"

#include "otql/losses.h"
#include "otql/profile.h"

namespace otql {

FlowPolicyImpl::FlowPolicyImpl(const AgentContext& ctx, const FlowConfig& c)
    : cfg(c), chunk_dim(ctx.horizon * ctx.act_dim) {
  normalizer = register_module("normalizer", ObsNormalizer(ctx));
  field = register_module("field", VectorField(chunk_dim, ctx.obs_dim, c));
}

torch::Tensor FlowPolicyImpl::sample(const torch::Tensor& c, int64_t nfe) {
  auto z = torch::randn({c.size(0), chunk_dim}, c.options());
  return euler_sample(field, z, c, nfe, cfg.clip, cfg.clip_value);
}

CFMTerm cfm_term(FlowPolicy& policy, const CouplingConfig& coupling, const ChunkBatch& batch,
                 const torch::Tensor& advantage, const torch::Tensor& weights) {
  const int64_t B = batch.obs.size(0), D = policy->chunk_dim;
  auto c = policy->normalizer->forward(batch.obs);
  auto z = torch::randn({B, D}, batch.actions.options());
  CouplingResult pairs;
  {
    ScopedPhase phase("coupling");  // cost matrix + Sinkhorn + pair sampling
    pairs = couple(coupling, {z, batch.actions, c, advantage});
  }
  // Per-dimension mask of the chunk tail: step i of H covers dims [i·da, (i+1)·da).
  auto mask = batch.valid.repeat_interleave(D / batch.valid.size(1), 1);
  auto t = torch::rand({B}, batch.actions.options());
  auto w = weights.defined() ? weights.index_select(0, pairs.a_idx) : torch::Tensor();
  auto loss = cfm_loss(policy->field, z.index_select(0, pairs.z_idx), batch.actions.index_select(0, pairs.a_idx),
                       c.index_select(0, pairs.a_idx), t, w, mask.index_select(0, pairs.a_idx));
  check_finite(loss, "CFM loss");
  return {loss,
          {{"ess", pairs.ess}, {"distinct_frac", pairs.distinct_frac}, {"sinkhorn_iters", double(pairs.sinkhorn_iters)}}};
}

Metrics cfm_step(FlowPolicy& policy, torch::optim::Optimizer& opt, const CouplingConfig& coupling,
                 const ChunkBatch& batch, const torch::Tensor& advantage, const torch::Tensor& weights) {
  ScopedPhase phase("flow_update");
  auto term = cfm_term(policy, coupling, batch, advantage, weights);
  opt.zero_grad();
  term.loss.backward();
  opt.step();
  Metrics m{{"actor_loss", term.loss.item<double>()}};
  m.insert(m.end(), term.diagnostics.begin(), term.diagnostics.end());
  return m;
}

void load_base_flow(FlowPolicy& policy, const std::string& path) {
  try {
    torch::serialize::InputArchive in;
    in.load_from(path);
    policy->load(in);
  } catch (const c10::Error& e) {
    throw std::invalid_argument("agent.base_checkpoint: " + path + ": not a flow_bc checkpoint of this shape: " +
                                e.what_without_backtrace());
  }
}

FlowBCAgent::FlowBCAgent(const FlowBCConfig& cfg, const AgentContext& ctx)
    : cfg_(cfg), policy_(ctx, cfg.flow), opt_(policy_->parameters(), torch::optim::AdamOptions(cfg.lr)) {
  policy_->to(ctx.device);
}

Metrics FlowBCAgent::update(const ChunkBatch& batch) { return cfm_step(policy_, opt_, cfg_.coupling, batch, {}); }

torch::Tensor FlowBCAgent::act(const torch::Tensor& obs) {
  torch::NoGradGuard g;
  return policy_->sample(policy_->normalizer->forward(obs), cfg_.flow.nfe);
}

}  // namespace otql
