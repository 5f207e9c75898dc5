#include "agents/edit_policy.h"

#include "otql/nn/tanh_gaussian.h"

namespace otql {

EditPolicyImpl::EditPolicyImpl(int64_t obs_dim, int64_t chunk_dim, const EditPolicyConfig& cfg)
    : scale(cfg.scale), target_entropy(-cfg.target_entropy_multiplier * double(chunk_dim)) {
  MLPOptions mo;
  mo.in = obs_dim + chunk_dim, mo.out = 2 * chunk_dim, mo.hidden = cfg.hidden;
  net = register_module("net", MLP(mo));
  log_alpha = register_parameter("log_alpha", torch::zeros({}));
}

torch::Tensor EditPolicyImpl::apply(const torch::Tensor& s, const torch::Tensor& a, const torch::Tensor& eps) {
  torch::NoGradGuard g;
  return (a + scale * tanh_gaussian_from_noise(net, torch::cat({s, a}, 1), eps)).clamp(-1, 1);
}

EditPolicyImpl::Terms EditPolicyImpl::losses(CriticEnsemble& critic, const torch::Tensor& s, const torch::Tensor& a) {
  const auto base = a.detach();
  auto e = tanh_gaussian_sample(net, torch::cat({s, base}, 1));
  auto edited = (base + scale * e.value).clamp(-1, 1);
  Terms t;
  {
    FrozenParameters frozen(*critic);
    t.q = -critic->forward(s, edited).mean(0).mean();
  }
  const auto alpha = log_alpha.exp();
  t.entropy = (e.log_prob * alpha.detach()).mean();
  const auto h = -e.log_prob.detach().mean();
  t.alpha = alpha * (h - target_entropy);
  t.total = t.q + t.entropy + t.alpha;
  t.entropy_estimate = h.item<double>();
  return t;
}

}  // namespace otql
