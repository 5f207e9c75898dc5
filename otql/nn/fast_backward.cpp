#include "otql/nn/fast_backward.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "otql/core/fast_math.h"
#include "otql/nn/critic.h"
#include "otql/nn/fast_kernels.h"
#include "otql/nn/flow.h"
#include "otql/nn/mlp.h"

namespace otql {

#define OTQL_KERNEL inline __attribute__((always_inline))

namespace {

// Element-wise parts, compiled for each ISA like the dense kernels (the project's baseline
// flags are SSE2). One row at a time: a row's values never depend on its neighbours.

// v ← act(h) in place and d ← act′(h), h the pre-activation in v: the forward of training keeps
// the derivative, not h, so the backward is one multiply. GELU: h Φ(h) through the fused
// forward's erf, derivative Φ(h) + h φ(h).
OTQL_KERNEL void act_train_body(float* v, float* d, int64_t n, int code) {
  switch (code) {
    case 1:
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) {
        const float x = v[i], e = fm::erf(x * 0.70710678f);
        v[i] = 0.5f * x * (1.f + e);  // the fused forward's expression, to the bit
        d[i] = 0.5f * (1.f + e) + x * 0.39894228f * fm::exp(-0.5f * x * x);
      }
      break;
    case 2:
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) {
        d[i] = v[i] > 0.f ? 1.f : 0.f;
        v[i] = fm::max(v[i], 0.f);
      }
      break;
    case 3:  // SiLU: h σ(h), derivative σ(h) (1 + h (1 − σ(h)))
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) {
        const float h = v[i], q = 1.f + fm::exp(-h), s = 1.f / q;
        v[i] = h / q;
        d[i] = s * (1.f + h * (1.f - s));
      }
      break;
    case 4:
      for (int64_t i = 0; i < n; ++i) {
        v[i] = std::tanh(v[i]);
        d[i] = 1.f - v[i] * v[i];
      }
      break;
    default:
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) d[i] = 1.f;
      break;
  }
}

// g ← g ⊙ d
OTQL_KERNEL void mul_body(float* g, const float* d, int64_t n) {
#pragma omp simd
  for (int64_t i = 0; i < n; ++i) g[i] *= d[i];
}

// g ← dL/da from g = dL/dy, y = (a − mean a)/σ: (g − mean g − y·mean(g⊙y)) / σ.
OTQL_KERNEL void ln_backward_body(float* g, const float* y, int64_t n, float inv) {
  float mg = 0, mgy = 0;
#pragma omp simd reduction(+ : mg, mgy)
  for (int64_t i = 0; i < n; ++i) mg += g[i], mgy += g[i] * y[i];
  mg /= float(n), mgy /= float(n);
#pragma omp simd
  for (int64_t i = 0; i < n; ++i) g[i] = inv * (g[i] - mg - y[i] * mgy);
}

// db[j] += Σ_r g[r][j]
OTQL_KERNEL void col_sum_body(const float* g, int64_t rows, int64_t n, float* db) {
  std::fill(db, db + n, 0.f);
  for (int64_t r = 0; r < rows; ++r) {
    const float* gr = g + r * n;
#pragma omp simd
    for (int64_t j = 0; j < n; ++j) db[j] += gr[j];
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
#define OTQL_ISA_VARIANTS(name, ret, params, args)                                      \
  __attribute__((target("avx512f"))) ret name##_avx512 params { return name##_body args; } \
  __attribute__((target("avx2,fma"))) ret name##_avx2 params { return name##_body args; }
#else
#define OTQL_ISA_VARIANTS(name, ret, params, args) \
  ret name##_avx512 params { return name##_body args; } \
  ret name##_avx2 params { return name##_body args; }
#endif
OTQL_ISA_VARIANTS(act_train, void, (float* v, float* d, int64_t n, int code), (v, d, n, code))
OTQL_ISA_VARIANTS(mul, void, (float* g, const float* d, int64_t n), (g, d, n))
OTQL_ISA_VARIANTS(ln_backward, void, (float* g, const float* y, int64_t n, float inv), (g, y, n, inv))
OTQL_ISA_VARIANTS(col_sum, void, (const float* g, int64_t rows, int64_t n, float* db), (g, rows, n, db))

void act_train(FastIsa isa, float* v, float* d, int64_t n, int code) {
  if (isa == FastIsa::avx512) act_train_avx512(v, d, n, code);
  else if (isa == FastIsa::avx2) act_train_avx2(v, d, n, code);
  else act_train_body(v, d, n, code);
}
void mul(FastIsa isa, float* g, const float* d, int64_t n) {
  if (isa == FastIsa::avx512) mul_avx512(g, d, n);
  else if (isa == FastIsa::avx2) mul_avx2(g, d, n);
  else mul_body(g, d, n);
}
void ln_backward(FastIsa isa, float* g, const float* y, int64_t n, float inv) {
  if (isa == FastIsa::avx512) ln_backward_avx512(g, y, n, inv);
  else if (isa == FastIsa::avx2) ln_backward_avx2(g, y, n, inv);
  else ln_backward_body(g, y, n, inv);
}
void col_sum(FastIsa isa, const float* g, int64_t rows, int64_t n, float* db) {
  if (isa == FastIsa::avx512) col_sum_avx512(g, rows, n, db);
  else if (isa == FastIsa::avx2) col_sum_avx2(g, rows, n, db);
  else col_sum_body(g, rows, n, db);
}

// dst [cols][rows] = srcᵀ, src [rows][cols]; in tiles of 16 × 16 so both sides stay in cache.
void transpose(const float* src, int64_t rows, int64_t cols, float* dst) {
  constexpr int64_t T = 16;
  for (int64_t r0 = 0; r0 < rows; r0 += T)
    for (int64_t c0 = 0; c0 < cols; c0 += T) {
      const int64_t r1 = std::min(rows, r0 + T), c1 = std::min(cols, c0 + T);
      for (int64_t r = r0; r < r1; ++r)
        for (int64_t c = c0; c < c1; ++c) dst[c * rows + r] = src[r * cols + c];
    }
}

const torch::TensorImpl* impl(const torch::Tensor& t) { return t.unsafeGetTensorImpl(); }

bool cpu_float(const std::vector<torch::Tensor>& ts) {
  for (const auto& t : ts)
    if (!t.is_cpu() || t.scalar_type() != torch::kFloat) return false;
  return true;
}

// Where each of `params` sits: (layer, 0 weight / 1 bias), or (−1, −1) for a tensor that is not
// a layer's (then it must not require grad).
struct Slot {
  int64_t layer = -1, which = -1;
};

// One part per trainable parameter for a block: written whole by the fused backward.
std::vector<torch::Tensor> empty_parts(const std::vector<torch::Tensor>& params) {
  std::vector<torch::Tensor> part(params.size());
  for (size_t i = 0; i < params.size(); ++i)
    if (params[i].requires_grad()) part[i] = torch::empty(params[i].sizes(), params[i].options().requires_grad(false));
  return part;
}

// Fills the summed loss/stats and the parts (in block order) of r from the blocks' results.
void collect(BlockGradients& r, const std::vector<double>& loss, const std::vector<double>& stats, bool with_stats,
             std::vector<std::vector<torch::Tensor>>& parts) {
  double l = 0, s = 0;
  for (size_t b = 0; b < loss.size(); ++b) l += loss[b], s += stats[b];
  r.loss = torch::tensor(float(l));
  if (with_stats) r.stats = torch::tensor(float(s));
  r.parts = std::move(parts);
}

}  // namespace

// Packs the layers from the parameters' own memory: W as [out][in] (Linear) or [in][out] (an
// ensemble head), each layout transposed once for the other product; both packings of every
// layer in one pack_layers call (split over the intra-op threads). keep_ holds the parameters
// the borrowed layers read.
void FastMLPGrad::pack(const std::vector<LayerParams>& layers) {
  fwd_.assign(layers.size(), FastLayer{}), bwd_.assign(layers.size(), FastLayer{});
  std::vector<fast_kernels::PackJob> jobs;
  const bool in_out = layout_ == Layout::in_out;
  for (size_t l = 0; l < layers.size(); ++l) {
    const auto& p = layers[l];
    // W [in][out] for the forward, Wᵀ [out][in] for dX (zero bias); whichever of the two is the
    // parameter's own layout is read in place (borrowed) where the width allows.
    jobs.push_back({p.w, in_out, p.in, p.out, p.b, &fwd_[l], /*borrow=*/true});
    jobs.push_back({p.w, !in_out, p.out, p.in, nullptr, &bwd_[l], /*borrow=*/true});
    fwd_[l].activation = p.activation, fwd_[l].layer_norm = p.layer_norm;
  }
  fast_kernels::pack_layers(jobs, isa_);
}

FastMLPGrad FastMLPGrad::from_mlp(MLPImpl& mlp, const std::string& activation, FastIsa isa) {
  FastMLPGrad f;
  f.layout_ = Layout::out_in, f.isa_ = isa;
  const int act = fast_kernels::activation_code(activation);
  std::vector<torch::Tensor> keep;  // the parameters' float memory, alive until packed
  std::vector<LayerParams> layers;
  for (const auto& child : mlp.children().front()->children()) {  // the Sequential's modules
    if (auto* lin = child->as<torch::nn::Linear>()) {
      auto w = lin->weight.detach().contiguous(), b = lin->bias.detach().contiguous();
      layers.push_back({w.data_ptr<float>(), b.data_ptr<float>(), w.size(1), w.size(0)});
      keep.push_back(w), keep.push_back(b);
    } else if (auto* ln = child->as<torch::nn::LayerNorm>()) {
      if (ln->options.elementwise_affine())
        throw std::invalid_argument("fast backward: LayerNorm with affine parameters is not supported");
      layers.back().layer_norm = true;
    } else {
      layers.back().activation = act;
    }
  }
  f.pack(layers);
  f.keep_ = std::move(keep);
  return f;
}

FastMLPGrad FastMLPGrad::from_critic_head(CriticEnsembleImpl& critic, int64_t k, FastIsa isa) {
  FastMLPGrad f;
  f.layout_ = Layout::in_out, f.isa_ = isa;
  const int act = fast_kernels::activation_code(critic.activation());
  const auto& params = critic.layers();
  std::vector<torch::Tensor> keep;
  std::vector<LayerParams> layers;
  for (size_t l = 0; l < params.size(); ++l) {
    auto w = params[l]->weight.detach().contiguous(), b = params[l]->bias.detach().contiguous();
    const int64_t in = w.size(1), out = w.size(2);
    const bool hidden = l + 1 < params.size();
    layers.push_back({w.data_ptr<float>() + k * in * out, b.data_ptr<float>() + k * out, in, out, hidden ? act : 0,
                      hidden && critic.layer_norm()});
    keep.push_back(w), keep.push_back(b);
  }
  f.pack(layers);
  f.keep_ = std::move(keep);
  return f;
}

const float* FastMLPGrad::forward(const float* x, int64_t rows, Workspace& w) const {
  // acts: per layer the derivative of its activation D_l [rows, out_l] (hidden layers), then its
  // output (X_{l+1}, or y for the last layer).
  size_t total = 0;
  for (size_t l = 0; l < fwd_.size(); ++l) total += size_t(rows * fwd_[l].out * (l + 1 < fwd_.size() ? 2 : 1));
  w.acts.resize(total), w.inv.resize(fwd_.size() * size_t(rows));
  w.x0 = x, w.rows = rows;
  const float* cur = x;
  float* p = w.acts.data();
  for (size_t l = 0; l < fwd_.size(); ++l) {
    const auto& L = fwd_[l];
    const bool last = l + 1 == fwd_.size();
    float* d = last ? nullptr : p;
    float* xn = last ? p : p + rows * L.out;
    fast_kernels::dense(isa_, L, cur, rows, xn);
    if (!last)
      for (int64_t r = 0; r < rows; ++r) {
        act_train(isa_, xn + r * L.out, d + r * L.out, L.out, L.activation);
        if (L.layer_norm) w.inv[l * size_t(rows) + size_t(r)] = fast_kernels::layer_norm(isa_, xn + r * L.out, L.out, L);
      }
    p += rows * L.out * (last ? 1 : 2);
    cur = xn;
  }
  return cur;
}

void FastMLPGrad::backward(const float* dy, Workspace& w, const std::vector<float*>& dW,
                           const std::vector<float*>& db) const {
  const size_t n = fwd_.size();
  if (n == 0) return;
  const int64_t rows = w.rows;
  // Offsets of D_l and X_{l+1} in acts, as forward laid them out.
  std::vector<size_t> off_d(n), off_x(n + 1, 0);
  size_t o = 0;
  for (size_t l = 0; l < n; ++l) {
    off_d[l] = o;
    if (l + 1 < n) o += size_t(rows * fwd_[l].out), off_x[l + 1] = o;
    o += size_t(rows * fwd_[l].out);
  }
  w.g.assign(dy, dy + rows * fwd_[n - 1].out);  // dL/dH of the output layer
  for (size_t l = n; l-- > 0;) {
    const auto& L = fwd_[l];
    const int64_t in = L.in, out = L.out;
    const float* X = l == 0 ? w.x0 : w.acts.data() + off_x[l];
    col_sum(isa_, w.g.data(), rows, out, db[l]);
    if (layout_ == Layout::in_out) {  // dW [in][out] = Xᵀ·dH: rows of Xᵀ against dH packed
      w.xt.resize(size_t(in * rows));
      transpose(X, rows, in, w.xt.data());
      fast_kernels::pack_or_borrow(w.g.data(), rows, out, isa_, w.tmp);
      fast_kernels::dense(isa_, w.tmp, w.xt.data(), in, dW[l]);
    } else {  // dW [out][in] = dHᵀ·X: rows of dHᵀ against X packed
      w.xt.resize(size_t(out * rows));
      transpose(w.g.data(), rows, out, w.xt.data());
      fast_kernels::pack_or_borrow(X, rows, in, isa_, w.tmp);
      fast_kernels::dense(isa_, w.tmp, w.xt.data(), out, dW[l]);
    }
    if (l == 0) break;  // no gradient for the input
    // dX_l = dH_l·Wᵀ, then back through layer l−1's LayerNorm and activation to dH_{l−1}.
    w.g2.resize(size_t(rows * in));
    fast_kernels::dense(isa_, bwd_[l], w.g.data(), rows, w.g2.data());
    const auto& P = fwd_[l - 1];
    const float* d = w.acts.data() + off_d[l - 1];
    for (int64_t r = 0; r < rows; ++r) {
      float* gr = w.g2.data() + r * in;
      if (P.layer_norm) ln_backward(isa_, gr, X + r * in, in, w.inv[(l - 1) * size_t(rows) + size_t(r)]);
      mul(isa_, gr, d + r * in, in);
    }
    std::swap(w.g, w.g2);
  }
}

bool fast_critic_grad_supported(CriticEnsembleImpl& critic) {
  return cpu_float(critic.parameters());
}

BlockGradients fast_critic_gradients(CriticEnsembleImpl& critic, const std::vector<torch::Tensor>& params,
                                     const torch::Tensor& s_in, const torch::Tensor& a_in, const torch::Tensor& y_in,
                                     FastIsa isa) {
  TORCH_CHECK(s_in.dim() == 2 && a_in.dim() == 2 && s_in.size(0) == a_in.size(0) && y_in.numel() == s_in.size(0),
              "fast critic gradients: s [B, ds], a [B, da] and y [B] expected");
  const auto& layers = critic.layers();
  std::vector<Slot> slot(params.size());
  for (size_t i = 0; i < params.size(); ++i) {
    for (size_t l = 0; l < layers.size(); ++l) {
      if (impl(params[i]) == impl(layers[l]->weight)) slot[i] = {int64_t(l), 0};
      if (impl(params[i]) == impl(layers[l]->bias)) slot[i] = {int64_t(l), 1};
    }
    TORCH_CHECK(slot[i].layer >= 0 || !params[i].requires_grad(), "fast critic gradients: parameter ", i,
                " is not one of the critic's layers");
  }
  auto s = s_in.to(torch::kCPU, torch::kFloat).contiguous();
  auto a = a_in.to(torch::kCPU, torch::kFloat).contiguous();
  auto y = y_in.to(torch::kCPU, torch::kFloat).contiguous().reshape({-1});
  const int64_t B = s.size(0), ds = s.size(1), da = a.size(1), din = ds + da, K = critic.num_critics();
  std::vector<FastMLPGrad> heads;
  for (int64_t k = 0; k < K; ++k) heads.push_back(FastMLPGrad::from_critic_head(critic, k, isa));
  TORCH_CHECK(heads.front().num_layers() == layers.size(), "fast critic gradients: layer count");

  const int64_t blocks = row_block_count(B, s.device());
  std::vector<std::vector<torch::Tensor>> parts(static_cast<size_t>(blocks));
  std::vector<double> loss(static_cast<size_t>(blocks), 0.0), stats(static_cast<size_t>(blocks), 0.0);
  const float *sp = s.data_ptr<float>(), *ap = a.data_ptr<float>(), *yp = y.data_ptr<float>();
  for_each_row_block(B, blocks, [&](int64_t b, int64_t lo, int64_t hi) {
    const int64_t rows = hi - lo;
    thread_local FastMLPGrad::Workspace w;  // one block per thread: reused across updates
    thread_local std::vector<float> cin, dq;
    cin.resize(size_t(rows * din)), dq.resize(size_t(rows));
    for (int64_t r = 0; r < rows; ++r) {  // [s, a], as CriticEnsemble::forward concatenates
      std::copy(sp + (lo + r) * ds, sp + (lo + r + 1) * ds, cin.data() + r * din);
      std::copy(ap + (lo + r) * da, ap + (lo + r + 1) * da, cin.data() + r * din + ds);
    }
    auto part = empty_parts(params);
    double l_sum = 0, q_sum = 0;
    for (int64_t k = 0; k < K; ++k) {
      const float* q = heads[size_t(k)].forward(cin.data(), rows, w);
      for (int64_t r = 0; r < rows; ++r) {
        const float e = q[r] - yp[lo + r];
        l_sum += double(e) * double(e), q_sum += double(q[r]);
        dq[size_t(r)] = 2.f * e / float(B);
      }
      std::vector<float*> dW(layers.size(), nullptr), db(layers.size(), nullptr);
      for (size_t i = 0; i < params.size(); ++i) {
        if (!part[i].defined()) continue;
        const auto& sl = slot[i];
        const auto& L = layers[size_t(sl.layer)];
        float* base = part[i].data_ptr<float>();
        if (sl.which == 0) dW[size_t(sl.layer)] = base + k * L->weight.size(1) * L->weight.size(2);
        else db[size_t(sl.layer)] = base + k * L->weight.size(2);
      }
      // A frozen layer still needs somewhere to write: scratch parts, dropped.
      std::vector<std::vector<float>> spare;
      for (size_t l = 0; l < layers.size(); ++l) {
        if (!dW[l]) spare.emplace_back(size_t(layers[l]->weight.size(1) * layers[l]->weight.size(2))), dW[l] = spare.back().data();
        if (!db[l]) spare.emplace_back(size_t(layers[l]->weight.size(2))), db[l] = spare.back().data();
      }
      heads[size_t(k)].backward(dq.data(), w, dW, db);
    }
    loss[size_t(b)] = l_sum / double(B), stats[size_t(b)] = q_sum / double(K * B);
    parts[size_t(b)] = std::move(part);
  });
  BlockGradients r;
  collect(r, loss, stats, /*with_stats=*/true, parts);
  return r;
}

namespace {
std::vector<torch::nn::Linear> linears(MLPImpl& mlp) {
  std::vector<torch::nn::Linear> out;
  for (const auto& child : mlp.children().front()->children())
    if (child->as<torch::nn::Linear>()) out.emplace_back(std::dynamic_pointer_cast<torch::nn::LinearImpl>(child));
  return out;
}
}  // namespace

bool fast_cfm_grad_supported(VectorFieldImpl& field, const std::vector<torch::Tensor>& params) {
  if (!field.is_mlp()) return false;
  MLPImpl& mlp = *field.mlp();
  for (const auto& child : mlp.children().front()->children())
    if (auto* ln = child->as<torch::nn::LayerNorm>())
      if (ln->options.elementwise_affine()) return false;
  std::vector<const torch::TensorImpl*> mine;
  for (const auto& lin : linears(mlp)) mine.push_back(impl(lin->weight)), mine.push_back(impl(lin->bias));
  for (const auto& p : params)
    if (p.requires_grad() && std::find(mine.begin(), mine.end(), impl(p)) == mine.end()) return false;
  return cpu_float(mlp.parameters());
}

BlockGradients fast_cfm_gradients(VectorFieldImpl& field, const std::string& activation,
                                  const std::vector<torch::Tensor>& params, const torch::Tensor& z,
                                  const torch::Tensor& a, const torch::Tensor& c, const torch::Tensor& t,
                                  const torch::Tensor& weights, const torch::Tensor& dim_mask, FastIsa isa) {
  TORCH_CHECK(fast_cfm_grad_supported(field, params), "fast CFM gradients: unsupported vector field or parameters");
  MLPImpl& mlp = *field.mlp();
  const auto lin = linears(mlp);
  std::vector<Slot> slot(params.size());
  for (size_t i = 0; i < params.size(); ++i)
    for (size_t l = 0; l < lin.size(); ++l) {
      if (impl(params[i]) == impl(lin[l]->weight)) slot[i] = {int64_t(l), 0};
      if (impl(params[i]) == impl(lin[l]->bias)) slot[i] = {int64_t(l), 1};
    }
  // The MLP's input and the regression target, as cfm_loss forms them (no gradient).
  torch::Tensor input, u;
  {
    torch::NoGradGuard g;
    auto tt = t.reshape({-1, 1});
    auto xt = tt * a + (1 - tt) * z;
    input = field.mlp_input(t, xt, c).to(torch::kCPU, torch::kFloat).contiguous();
    u = (a - z).to(torch::kCPU, torch::kFloat).contiguous();
  }
  auto wv = weights.defined() ? weights.to(torch::kCPU, torch::kFloat).contiguous().reshape({-1}) : torch::Tensor();
  auto mv = dim_mask.defined() ? dim_mask.to(torch::kCPU, torch::kFloat).contiguous() : torch::Tensor();
  const int64_t B = input.size(0), din = input.size(1), D = u.size(1);
  const FastMLPGrad net = FastMLPGrad::from_mlp(mlp, activation, isa);

  const int64_t blocks = row_block_count(B, input.device());
  std::vector<std::vector<torch::Tensor>> parts(static_cast<size_t>(blocks));
  std::vector<double> loss(static_cast<size_t>(blocks), 0.0), stats(static_cast<size_t>(blocks), 0.0);
  const float *ip = input.data_ptr<float>(), *up = u.data_ptr<float>();
  const float* wp = wv.defined() ? wv.data_ptr<float>() : nullptr;
  const float* mp = mv.defined() ? mv.data_ptr<float>() : nullptr;
  for_each_row_block(B, blocks, [&](int64_t b, int64_t lo, int64_t hi) {
    const int64_t rows = hi - lo;
    thread_local FastMLPGrad::Workspace w;  // one block per thread: reused across updates
    thread_local std::vector<float> dv;
    dv.resize(size_t(rows * D));
    const float* v = net.forward(ip + lo * din, rows, w);
    double l_sum = 0;
    for (int64_t r = 0; r < rows; ++r) {
      const int64_t j = lo + r;
      const float wj = wp ? wp[j] : 1.f;
      float err = 0;
      for (int64_t d = 0; d < D; ++d) {
        const float m = mp ? mp[j * D + d] : 1.f;
        const float e = v[r * D + d] - up[j * D + d];
        err += m * e * e;
        dv[size_t(r * D + d)] = 2.f * wj * m * e / float(B);
      }
      l_sum += double(wj) * double(err);
    }
    auto part = empty_parts(params);
    std::vector<float*> dW(lin.size(), nullptr), db(lin.size(), nullptr);
    for (size_t i = 0; i < params.size(); ++i)
      if (part[i].defined()) (slot[i].which == 0 ? dW : db)[size_t(slot[i].layer)] = part[i].data_ptr<float>();
    std::vector<std::vector<float>> spare;  // frozen layers: scratch, dropped
    for (size_t l = 0; l < lin.size(); ++l) {
      if (!dW[l]) spare.emplace_back(size_t(lin[l]->weight.numel())), dW[l] = spare.back().data();
      if (!db[l]) spare.emplace_back(size_t(lin[l]->bias.numel())), db[l] = spare.back().data();
    }
    net.backward(dv.data(), w, dW, db);
    loss[size_t(b)] = l_sum / double(B);
    parts[size_t(b)] = std::move(part);
  });
  BlockGradients r;
  collect(r, loss, stats, /*with_stats=*/false, parts);
  return r;
}

}  // namespace otql
