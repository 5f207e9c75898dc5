#include "agents/qam.h"

#include <cmath>

#include "otql/nn/losses.h"

namespace otql {

namespace {
// The rows' velocity at one time for every row: field(t·1, x, s).
torch::Tensor velocity(VectorField& f, const torch::Tensor& s, const torch::Tensor& x, double t) {
  return f->forward(torch::full({x.size(0)}, t, x.options()), x, s);
}

// Global-norm clip of the gradients an optimizer is about to apply (qam: optax clip_by_global_norm).
void clip_gradients(torch::optim::Optimizer& opt, double max_norm) {
  if (max_norm <= 0) return;
  std::vector<torch::Tensor> params;
  for (auto& g : opt.param_groups())
    for (auto& p : g.params()) params.push_back(p);
  torch::nn::utils::clip_grad_norm_(params, max_norm);
}
}  // namespace

QAMModelImpl::QAMModelImpl(const AgentContext& ctx, const QAMConfig& cfg) : FlowCriticModelImpl(ctx, cfg.flow, cfg.critic) {
  bc_flow = register_module("bc_flow", FlowPolicy(ctx, cfg.flow));
  target_bc_flow = register_module("target_bc_flow", FlowPolicy(ctx, cfg.flow));
  hard_update(*target_bc_flow, *bc_flow);
  for (auto& p : target_bc_flow->parameters()) p.requires_grad_(false);
  if (cfg.fql_alpha > 0 && cfg.edit.scale > 0)
    throw std::invalid_argument("agent.fql_alpha and agent.edit.scale: at most one of them may be non-zero "
                                "(QAM-F or QAM-E; qam.py:365)");
  const int64_t D = flow->chunk_dim;
  if (cfg.fql_alpha > 0) {
    MLPOptions mo;
    mo.in = ctx.obs_dim + D, mo.out = D, mo.hidden = cfg.flow.hidden, mo.activation = cfg.flow.activation;
    one_step = register_module("one_step", MLP(mo));
  }
  if (cfg.edit.scale > 0) edit = register_module("edit", EditPolicy(ctx.obs_dim, D, cfg.edit));
}

QAMAgent::QAMAgent(const QAMConfig& cfg, const AgentContext& ctx)
    : FlowCriticAgent(cfg, ctx, QAMModel(ctx, cfg)),
      bc_opt_(model_->bc_flow->parameters(), torch::optim::AdamOptions(cfg.bc_lr)) {
  if (model_->one_step)
    one_step_opt_ = std::make_unique<torch::optim::Adam>(model_->one_step->parameters(), torch::optim::AdamOptions(cfg.actor_lr));
  if (model_->edit)
    edit_opt_ = std::make_unique<torch::optim::Adam>(model_->edit->parameters(), torch::optim::AdamOptions(cfg.edit.lr));
}

std::vector<torch::optim::Optimizer*> QAMAgent::optimizers() {
  std::vector<torch::optim::Optimizer*> out{&actor_opt_, &critic_opt_, &bc_opt_};
  if (one_step_opt_) out.push_back(one_step_opt_.get());
  if (edit_opt_) out.push_back(edit_opt_.get());
  return out;
}

int64_t QAMAgent::noise_dim() const { return (model_->edit ? 2 : 1) * model_->flow->chunk_dim; }

torch::Tensor QAMAgent::sample(const torch::Tensor& s, const torch::Tensor& z, const torch::Tensor& eps, int64_t n) {
  torch::NoGradGuard g;
  const auto c = n == 1 ? s : s.repeat_interleave(n, 0);
  torch::Tensor a;
  if (model_->one_step) {
    a = model_->one_step->forward(torch::cat({c, z}, 1)).clamp(-1, 1);
  } else {
    auto& flow = cfg_.inv_temp == 0 ? model_->bc_flow : model_->flow;
    a = integrate_noise(flow->field, flow->cfg, z, c, cfg_.flow.nfe, true, 1.0, cfg_.fast_sampling);
    if (model_->edit) a = model_->edit->apply(c, a, eps);
  }
  return pick_best(model_->critic, c, a, n);
}

QAMAgent::OneStepTerms QAMAgent::one_step_terms(const torch::Tensor& s, const torch::Tensor& z) {
  auto& flow = model_->flow;
  const auto target = integrate_noise(flow->field, flow->cfg, z, s, cfg_.flow.nfe, true, 1.0, cfg_.fast_sampling);
  auto mu = model_->one_step->forward(torch::cat({s, z}, 1));
  OneStepTerms t;
  t.distill = (mu - target).pow(2).mean();
  {
    FrozenParameters frozen(*model_->critic);
    t.q = -model_->critic->forward(s, mu.clamp(-1, 1)).mean(0).mean();
  }
  t.total = t.q + cfg_.fql_alpha * t.distill;
  return t;
}

torch::Tensor QAMAgent::act(const torch::Tensor& obs) { return act_from_noise(obs, act_noise(obs, cfg_.num_samples, noise_dim())); }

torch::Tensor QAMAgent::act_from_noise(const torch::Tensor& obs, const torch::Tensor& noise) {
  const int64_t D = model_->flow->chunk_dim, n = cfg_.num_samples;
  const auto rows = noise_rows(obs, noise, n, noise_dim());
  const auto s = model_->flow->normalizer->forward(obs);
  if (!model_->edit) return sample(s, rows, {}, n);
  return sample(s, rows.slice(1, 0, D), rows.slice(1, D, 2 * D), n);
}

ActPath QAMAgent::act_path() {
  if (model_->edit) return {};  // two noises: no exported form
  if (model_->one_step) {
    if (cfg_.num_samples > 1) return {};  // the one-step path has no ranking in the exported form
    ActPath p;
    p.kind = "one_step";
    p.normalizer = model_->flow->normalizer.get();
    p.actor = model_->one_step.get();
    p.clip = true;
    return p;
  }
  auto p = FlowCriticAgent::act_path();
  if (cfg_.inv_temp == 0) p.field = model_->bc_flow->field.get();
  return p;
}

double QAMAgent::sigma(double t, int64_t steps) {
  const double h = 1.0 / double(steps);
  return std::sqrt(2.0 * (1.0 - t + h) / (t + h));
}

VectorField& QAMAgent::base_field() { return cfg_.target_base ? model_->target_bc_flow->field : model_->bc_flow->field; }

QAMAgent::Adjoint QAMAgent::adjoint(const torch::Tensor& s, const torch::Tensor& x0, const torch::Tensor& eps) {
  const int64_t T = cfg_.flow.nfe, B = x0.size(0);
  const double h = 1.0 / double(T);
  auto& fine = model_->flow->field;
  auto& base = base_field();
  std::vector<torch::Tensor> xs;
  torch::Tensor x = x0;
  {  // 3. The forward rollout, without gradient.
    torch::NoGradGuard g;
    for (int64_t i = 0; i < T; ++i) {
      const double t = double(i) * h;
      xs.push_back(x);
      if (i < T - 1) {
        auto v = velocity(fine, s, x, t);
        x = x + h * (2 * v - x / (t + h)) + std::sqrt(h) * sigma(t, T) * eps[i];
      } else {
        x = x + h * velocity(base, s, x, t);
      }
    }
  }
  // 4. The adjoint at x_T: −inv_temp·∇_a mean_k Q(s, clip(a)).
  auto a = x.detach().requires_grad_(true);
  auto& critic = cfg_.target_critic_grad ? model_->target_critic : model_->critic;
  torch::Tensor adj;
  {
    FrozenParameters frozen(*critic);
    auto q = critic->forward(s, cfg_.clip_adjoint ? a.clamp(-1, 1) : a).mean(0).sum();
    adj = -cfg_.inv_temp * torch::autograd::grad({q}, {a})[0];
  }
  // The lean adjoint ODE backward through the base drift b(x) = 2v_β(s, x, t_i + h) − x/(t_i + h).
  std::vector<torch::Tensor> adjs(static_cast<size_t>(T));
  {
    FrozenParameters frozen(*base);
    for (int64_t i = T - 1; i >= 0; --i) {
      const double t = double(i) * h;
      auto xi = xs[size_t(i)].detach().requires_grad_(true);
      auto b = 2 * velocity(base, s, xi, t + h) - xi / (t + h);
      adj = adj + h * torch::autograd::grad({b}, {xi}, {adj})[0];
      adj = adj.detach();
      adjs[size_t(i)] = adj;
    }
  }
  Adjoint out;
  out.xs = torch::cat(xs, 0);
  std::vector<torch::Tensor> ts;
  for (int64_t i = 0; i < T; ++i) ts.push_back(torch::full({B}, double(i) * h, x0.options()));
  out.ts = torch::cat(ts, 0);
  out.adj = torch::cat(adjs, 0);
  out.x_final = x.detach();
  return out;
}

torch::Tensor QAMAgent::adjoint_loss(const torch::Tensor& s, const Adjoint& a) {
  const int64_t T = cfg_.flow.nfe, B = s.size(0);
  auto s_rep = s.repeat({T, 1});  // rows i·B + b
  std::vector<double> sig;
  for (int64_t i = 0; i < T; ++i) sig.push_back(sigma(double(i) / double(T), T));
  auto sigma_rows = torch::tensor(sig, a.xs.options()).repeat_interleave(B).unsqueeze(1);
  torch::Tensor v_base;
  {
    torch::NoGradGuard g;
    v_base = base_field()->forward(a.ts, a.xs, s_rep);
  }
  auto v_fine = model_->flow->field->forward(a.ts, a.xs, s_rep);
  auto r = (v_fine - v_base) * (2.0 / sigma_rows) + sigma_rows * a.adj;
  return r.pow(2).sum() / double(B);  // mean over the batch of the sum over steps and dimensions
}

Metrics QAMAgent::update(const ChunkBatch& b) {
  auto& fine = model_->flow;
  auto s = fine->normalizer->forward(b.obs);
  auto s_next = fine->normalizer->forward(b.next_obs);
  const int64_t T = cfg_.flow.nfe, B = s.size(0), D = fine->chunk_dim;
  // a′ from what acts (the fine flow's ODE; QAM-F's one-step policy; QAM-E's edited samples).
  torch::Tensor y;
  if (!model_->one_step && !model_->edit && cfg_.inv_temp > 0) {
    y = flow_td_target(b, s_next);
  } else {
    const int64_t n = cfg_.target_n();
    auto z = torch::randn({B * n, D}, s.options());
    auto eps = model_->edit ? torch::randn({B * n, D}, s.options()) : torch::Tensor();
    y = td_target(model_->target_critic, b, s_next, sample(s_next, z, eps, n), cfg_.critic.target_rho(), cfg_.fast_sampling);
  }
  Metrics extra;
  // QAM-F / QAM-E, against the critic and the fine flow before their steps.
  if (model_->one_step) {
    auto t = one_step_terms(s.detach(), torch::randn({B, D}, s.options()));
    check_finite(t.total, "QAM-F one-step policy loss");
    one_step_opt_->zero_grad();
    t.total.backward();
    clip_gradients(*one_step_opt_, cfg_.grad_clip);
    one_step_opt_->step();
    extra.push_back({"fql_distill_loss", t.distill.item<double>()});
    extra.push_back({"fql_q_loss", t.q.item<double>()});
  }
  if (model_->edit) {
    const auto a = integrate_noise(fine->field, fine->cfg, torch::randn({B, D}, s.options()), s, T, true, 1.0,
                                   cfg_.fast_sampling);
    auto e = model_->edit->losses(model_->critic, s.detach(), a);
    check_finite(e.total, "QAM-E edit-policy loss");
    edit_opt_->zero_grad();
    e.total.backward();
    clip_gradients(*edit_opt_, cfg_.grad_clip);
    edit_opt_->step();
    extra.push_back({"edit_q_loss", e.q.item<double>()});
    extra.push_back({"edit_entropy", e.entropy_estimate});
  }
  // 1. Critic.
  auto m = critic_step(model_->critic, critic_opt_, s, b.actions, y, cfg_.fast_gradients);
  // 2. The BC flow (per-dimension mean, whole-chunk mask as qam's).
  bc_opt_.zero_grad();
  auto bc = cfm_term(model_->bc_flow, independent_coupling(), whole_chunk_mask(b)).loss / double(fine->chunk_dim);
  check_finite(bc, "QAM BC flow loss");
  bc.backward();
  clip_gradients(bc_opt_, cfg_.grad_clip);
  bc_opt_.step();
  // 3-5. Adjoint matching on the fine flow.
  auto x0 = torch::randn({B, D}, s.options());
  auto eps = torch::randn({std::max<int64_t>(T - 1, 1), B, D}, s.options());
  const auto adj = adjoint(s.detach(), x0, eps);
  actor_opt_.zero_grad();
  auto loss = adjoint_loss(s.detach(), adj);
  check_finite(loss, "QAM adjoint-matching loss");
  loss.backward();
  clip_gradients(actor_opt_, cfg_.grad_clip);
  actor_opt_.step();
  // 6. Targets.
  ema_update(*model_->target_critic, *model_->critic, cfg_.critic.tau);
  ema_update(*model_->target_bc_flow, *model_->bc_flow, cfg_.critic.tau);
  m.push_back({"actor_loss", loss.item<double>()});
  m.push_back({"bc_loss", bc.item<double>()});
  m.push_back({"adjoint_norm", adj.adj.norm().item<double>() / std::sqrt(double(T * B))});
  m.insert(m.end(), extra.begin(), extra.end());
  return m;
}

}  // namespace otql
