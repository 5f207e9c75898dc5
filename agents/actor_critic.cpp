#include "agents/actor_critic.h"

#include "otql/nn/losses.h"
#include "otql/core/profile.h"
#include "otql/core/tensor_trace.h"
#include "otql/nn/fast_backward.h"
#include "otql/nn/fast_forward.h"
#include "otql/nn/row_blocks.h"

namespace otql {

torch::Tensor td_target(CriticEnsemble& target, const ChunkBatch& b, const torch::Tensor& s_next,
                        const torch::Tensor& a_next, double rho, bool fused) {
  ScopedPhase phase("target");
  torch::NoGradGuard g;
  torch::Tensor q_next;  // [K, B]
  if (fused && s_next.is_cpu()) {
    q_next = FastCritic(*target, best_fast_isa(), FastWeights::borrow).forward(s_next, a_next);
  } else {
    // Q̄ as [B, K] row blocks (map_row_blocks concatenates along rows), then back to [K, B].
    q_next = map_row_blocks(s_next.size(0), s_next.device(), [&](int64_t lo, int64_t hi) {
               return target->forward(s_next.slice(0, lo, hi), a_next.slice(0, lo, hi)).t();
             }).t();
  }
  auto y = b.reward + b.discount * b.bootstrap * pessimistic_value(q_next, rho);
  TensorTrace::record("td_target.y", y);
  return y;
}

Metrics critic_step(CriticEnsemble& critic, torch::optim::Optimizer& opt, const torch::Tensor& s,
                    const torch::Tensor& actions, const torch::Tensor& y, bool fused) {
  ScopedPhase phase("critic_update");
  const int64_t B = s.size(0);
  const auto params = critic->parameters();
  // L_Q as a sum over row blocks (each block's share: Σ_k Σ_{j in block} (Q_k − y_j)² / B),
  // differentiated block by block on the intra-op threads: by the fused backward, or autograd.
  BlockGradients r;
  if (fused && s.is_cpu() && actions.is_cpu() && fast_critic_grad_supported(*critic)) {
    r = fast_critic_gradients(*critic, params, s, actions, y);
  } else {
    r = row_block_gradients(B, s.device(), params, [&](int64_t lo, int64_t hi) {
      auto q = critic->forward(s.slice(0, lo, hi), actions.slice(0, lo, hi));
      auto share = (q - y.slice(0, lo, hi).unsqueeze(0)).pow(2).sum() / double(B);
      return BlockLoss{share, q.detach().sum() / double(q.size(0) * B)};
    });
  }
  check_finite(r.loss, "critic loss");
  apply_gradients(opt, params, r);
  return {{"critic_loss", r.loss.item<double>()}, {"q_mean", r.stats.item<double>()}};
}

namespace {
bool can_fuse(bool fused, VectorField& field, const torch::Tensor& c) { return fused && c.is_cpu() && field->is_mlp(); }
}  // namespace

torch::Tensor best_of_n(FlowPolicy& policy, CriticEnsemble& critic, const torch::Tensor& c, int64_t n, int64_t nfe,
                        bool fused) {
  // Noise for all B·n candidates is drawn first, in one call: the random stream is the
  // same whichever way the states are then split over threads.
  auto z = policy->noise(c.size(0) * n, c);
  TensorTrace::record("best_of_n.noise", z);
  auto chunks = best_of_n_from(policy, critic, c, z, n, nfe, fused);
  TensorTrace::record("best_of_n.chunks", chunks);
  return chunks;
}

torch::Tensor best_of_n_from(FlowPolicy& policy, CriticEnsemble& critic, const torch::Tensor& c, const torch::Tensor& z,
                             int64_t n, int64_t nfe, bool fused) {
  ScopedPhase phase("target");  // flow sampling + ranking (also at inference)
  torch::NoGradGuard g;
  if (can_fuse(fused, policy->field, c)) {
    const auto& fc = policy->cfg;
    // Built per call, over weights that do not change during it: the critic's are read in place.
    FastBestOfN fast(*policy->field, fc.activation, *critic, critic->activation(), critic->layer_norm(), nfe, fc.clip,
                     fc.clip_value, best_fast_isa(), FastWeights::borrow);
    return fast.sample_from(c, z, n);
  }
  return map_row_blocks(c.size(0), c.device(), [&](int64_t lo, int64_t hi) {
    auto cb = c.slice(0, lo, hi);
    auto cc = n == 1 ? cb : cb.repeat_interleave(n, 0);
    return pick_best(critic, cc, policy->integrate(z.slice(0, lo * n, hi * n), cc, nfe), n);
  });
}

torch::Tensor pick_best(CriticEnsemble& critic, const torch::Tensor& c_rep, const torch::Tensor& a, int64_t n) {
  if (n == 1) return a;
  torch::NoGradGuard g;
  const int64_t B = a.size(0) / n;
  auto q = critic->forward(c_rep, a).mean(0).view({B, n});
  auto best = q.argmax(1) + torch::arange(B, q.options().dtype(torch::kLong)) * n;
  return a.index_select(0, best);
}

torch::Tensor integrate_noise(VectorField& field, const FlowConfig& cfg, const torch::Tensor& z, const torch::Tensor& c,
                              int64_t nfe, bool clip, double clip_value, bool fused) {
  torch::NoGradGuard g;
  if (can_fuse(fused, field, c)) return FastBestOfN(*field, cfg.activation, nfe, clip, clip_value).sample_from(c, z, 1);
  return euler_sample(field, z, c, nfe, clip, clip_value);
}

std::pair<torch::Tensor, double> advantage(CriticEnsemble& critic, FlowPolicy& policy, const torch::Tensor& s,
                                           const torch::Tensor& actions, int64_t kv, int64_t nfe, bool fused) {
  ScopedPhase phase("advantage");
  torch::NoGradGuard g;
  auto z = policy->noise(s.size(0) * kv, s);
  TensorTrace::record("advantage.noise", z);
  if (can_fuse(fused, policy->field, s)) {
    // The kv samples of every state in one fused pass, then both critic evaluations fused.
    auto s_rep = s.repeat_interleave(kv, 0);
    const auto& fc = policy->cfg;
    auto a_hat = FastBestOfN(*policy->field, fc.activation, nfe, fc.clip, fc.clip_value).sample_from(s_rep, z, 1);
    FastCritic q(*critic, best_fast_isa(), FastWeights::borrow);
    auto q_data = q.forward(s, actions).mean(0);
    auto v_hat = q.forward(s_rep, a_hat).mean(0).view({s.size(0), kv}).mean(1);
    TensorTrace::record("advantage.adv", q_data - v_hat);
    return {q_data - v_hat, v_hat.mean().item<double>()};
  }
  // Per state: [mean_k Q_k(s, a), V̂(s)].
  auto qv = map_row_blocks(s.size(0), s.device(), [&](int64_t lo, int64_t hi) {
    auto sb = s.slice(0, lo, hi);
    auto q_data = critic->forward(sb, actions.slice(0, lo, hi)).mean(0);
    auto s_rep = sb.repeat_interleave(kv, 0);
    auto a_hat = policy->integrate(z.slice(0, lo * kv, hi * kv), s_rep, nfe);
    auto v_hat = critic->forward(s_rep, a_hat).mean(0).view({hi - lo, kv}).mean(1);
    return torch::stack({q_data, v_hat}, 1);
  });
  auto v_hat = qv.select(1, 1);
  TensorTrace::record("advantage.adv", qv.select(1, 0) - v_hat);
  return {qv.select(1, 0) - v_hat, v_hat.mean().item<double>()};
}

CouplingConfig independent_coupling() {
  CouplingConfig c;
  c.kind = "independent";
  return c;
}

FrozenParameters::FrozenParameters(torch::nn::Module& m) {
  for (auto& p : m.parameters())
    if (p.requires_grad()) params_.push_back(p), p.requires_grad_(false);
}

FrozenParameters::~FrozenParameters() {
  for (auto& p : params_) p.requires_grad_(true);
}

}  // namespace otql
