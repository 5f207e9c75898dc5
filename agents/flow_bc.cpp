#include "agents/flow_bc.h"

#include <sstream>

#include "otql/core/files.h"

#include "otql/nn/fast_backward.h"
#include "otql/nn/losses.h"
#include "otql/core/profile.h"
#include "otql/core/tensor_trace.h"
#include "otql/nn/row_blocks.h"

namespace otql {

FlowPolicyImpl::FlowPolicyImpl(const AgentContext& ctx, const FlowConfig& c)
    : cfg(c), chunk_dim(ctx.horizon * ctx.act_dim) {
  normalizer = register_module("normalizer", ObsNormalizer(ctx));
  field = register_module("field", VectorField(chunk_dim, ctx.obs_dim, c, ctx.horizon));
}

torch::Tensor FlowPolicyImpl::sample(const torch::Tensor& c, int64_t nfe) { return integrate(noise(c.size(0), c), c, nfe); }

torch::Tensor FlowPolicyImpl::noise(int64_t rows, const torch::Tensor& c) const {
  return torch::randn({rows, chunk_dim}, c.options());
}

torch::Tensor FlowPolicyImpl::integrate(const torch::Tensor& z, const torch::Tensor& c, int64_t nfe) {
  return euler_sample(field, z, c, nfe, cfg.clip, cfg.clip_value);
}

CFMPairs cfm_pairs(FlowPolicy& policy, const CouplingConfig& coupling, const ChunkBatch& batch,
                   const torch::Tensor& advantage, const torch::Tensor& weights) {
  const int64_t B = batch.obs.size(0), D = policy->chunk_dim;
  auto c = policy->normalizer->forward(batch.obs);
  auto z = torch::randn({B, D}, batch.actions.options());
  TensorTrace::record("cfm.noise", z);
  CouplingResult pairs;
  {
    ScopedPhase phase("coupling");  // cost matrix + Sinkhorn + pair sampling
    pairs = couple(coupling, {z, batch.actions, c, advantage});
  }
  // Per-dimension mask of the chunk tail: step i of H covers dims [i·da, (i+1)·da).
  auto mask = batch.valid.repeat_interleave(D / batch.valid.size(1), 1);
  CFMPairs p;
  p.t = torch::rand({B}, batch.actions.options());
  TensorTrace::record("cfm.t", p.t);
  p.w = weights.defined() ? weights.index_select(0, pairs.a_idx) : torch::Tensor();
  p.z = z.index_select(0, pairs.z_idx);
  p.a = batch.actions.index_select(0, pairs.a_idx);
  p.c = c.index_select(0, pairs.a_idx);
  p.mask = mask.index_select(0, pairs.a_idx);
  p.diagnostics = {{"ess", pairs.ess}, {"distinct_frac", pairs.distinct_frac},
                   {"sinkhorn_iters", double(pairs.sinkhorn_iters)}};
  if (pairs.cond_match >= 0) p.diagnostics.push_back({"cond_match", pairs.cond_match});
  return p;
}

ChunkBatch whole_chunk_mask(const ChunkBatch& batch) {
  ChunkBatch b = batch;
  b.valid = batch.valid.narrow(1, batch.valid.size(1) - 1, 1).expand_as(batch.valid).contiguous();
  return b;
}

torch::Tensor pairs_loss(FlowPolicy& policy, const CFMPairs& p, int64_t lo, int64_t hi) {
  return cfm_loss(policy->field, rows(p.z, lo, hi), rows(p.a, lo, hi), rows(p.c, lo, hi), rows(p.t, lo, hi),
                  rows(p.w, lo, hi), rows(p.mask, lo, hi));
}

CFMTerm cfm_term(FlowPolicy& policy, const CouplingConfig& coupling, const ChunkBatch& batch,
                 const torch::Tensor& advantage, const torch::Tensor& weights) {
  auto p = cfm_pairs(policy, coupling, batch, advantage, weights);
  auto loss = pairs_loss(policy, p, 0, p.z.size(0));
  check_finite(loss, "CFM loss");
  return {loss, p.diagnostics};
}

Metrics cfm_step(FlowPolicy& policy, torch::optim::Optimizer& opt, const CouplingConfig& coupling,
                 const ChunkBatch& batch, const torch::Tensor& advantage, const torch::Tensor& weights, bool fused,
                 const std::function<void()>& beside_coupling) {
  ScopedPhase phase("flow_update");
  CFMPairs p;
  run_alongside([&] { p = cfm_pairs(policy, coupling, batch, advantage, weights); }, beside_coupling);
  const int64_t B = p.z.size(0);
  const auto params = policy->parameters();
  // The pairs are fixed by now, so the loss is a sum over row blocks of pairs (each block's
  // mean × its share of rows), differentiated block by block on the intra-op threads: by the
  // fused backward, or autograd.
  BlockGradients r;
  if (fused && p.z.is_cpu() && fast_cfm_grad_supported(*policy->field, params)) {
    r = fast_cfm_gradients(*policy->field, policy->cfg.activation, params, p.z, p.a, p.c, p.t, p.w, p.mask);
  } else {
    r = row_block_gradients(B, p.z.device(), params, [&](int64_t lo, int64_t hi) {
      return BlockLoss{pairs_loss(policy, p, lo, hi) * (double(hi - lo) / double(B)), {}};
    });
  }
  check_finite(r.loss, "CFM loss");
  apply_gradients(opt, params, r);
  Metrics m{{"actor_loss", r.loss.item<double>()}};
  m.insert(m.end(), p.diagnostics.begin(), p.diagnostics.end());
  return m;
}

void load_base_flow(FlowPolicy& policy, const std::string& path) {
  require_regular_file(path, "agent.base_checkpoint");
  try {
    std::istringstream archive(unseal_checkpoint(path));  // verified by the checkpoint's own checksum
    torch::serialize::InputArchive in;
    in.load_from(archive);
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

Metrics FlowBCAgent::update(const ChunkBatch& batch) {
  return cfm_step(policy_, opt_, cfg_.coupling, batch, {}, {}, cfg_.fast_gradients);
}

torch::Tensor FlowBCAgent::act(const torch::Tensor& obs) { return act_from_noise(obs, act_noise(obs, 1, policy_->chunk_dim)); }

torch::Tensor FlowBCAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  torch::NoGradGuard g;
  return policy_->integrate(noise_rows(obs, noise, 1, policy_->chunk_dim), policy_->normalizer->forward(obs),
                            cfg_.flow.nfe);
}

ActPath FlowBCAgent::act_path() {
  ActPath p;
  p.kind = "flow";
  p.normalizer = policy_->normalizer.get();
  p.field = policy_->field.get();
  p.nfe = cfg_.flow.nfe, p.clip = policy_->cfg.clip, p.clip_value = policy_->cfg.clip_value;
  return p;
}

}  // namespace otql
