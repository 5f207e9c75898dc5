#include "otql/fast_forward.h"

#include <algorithm>
#include <cmath>

#include "otql/critic.h"
#include "otql/fast_math.h"
#include "otql/flow.h"
#include "otql/mlp.h"

namespace otql {

#define OTQL_KERNEL inline __attribute__((always_inline))

namespace {

std::vector<float> to_vec(const torch::Tensor& t) {
  auto c = t.detach().to(torch::kCPU, torch::kFloat).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

int activation_code(const std::string& name) {
  if (name == "gelu") return 1;
  if (name == "relu") return 2;
  if (name == "silu") return 3;
  if (name == "tanh") return 4;
  throw std::invalid_argument("fast forward: unknown activation '" + name + "'");
}

// erf by Abramowitz & Stegun 7.1.26 (|error| < 1.5e-7), branch-free so that it vectorizes.
OTQL_KERNEL float fast_erf(float x) {
  const float s = x < 0 ? -1.f : 1.f, a = x * s;
  const float t = 1.f / (1.f + 0.3275911f * a);
  const float p = t * (0.254829592f + t * (-0.284496736f + t * (1.421413741f + t * (-1.453152027f + t * 1.061405429f))));
  return s * (1.f - p * fm::exp(-a * a));
}

// The kernels are compiled twice, for baseline x86-64 (SSE2: the project's flags, where they ran
// at ~18 GFLOP/s) and with AVX2 + FMA, and picked by a CPU feature test at run time.
OTQL_KERNEL void activate_body(float* v, int64_t n, int code) {
  switch (code) {
    case 1:
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) v[i] = 0.5f * v[i] * (1.f + fast_erf(v[i] * 0.70710678f));
      break;
    case 2:
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) v[i] = std::max(v[i], 0.f);
      break;
    case 3:
#pragma omp simd
      for (int64_t i = 0; i < n; ++i) v[i] = v[i] / (1.f + fm::exp(-v[i]));
      break;
    case 4:
      for (int64_t i = 0; i < n; ++i) v[i] = std::tanh(v[i]);
      break;
    default:
      break;
  }
}

void layer_norm(float* v, int64_t n, const std::vector<float>& w, const std::vector<float>& b) {
  double m = 0, s2 = 0;
  for (int64_t i = 0; i < n; ++i) m += v[i];
  m /= double(n);
  for (int64_t i = 0; i < n; ++i) s2 += (v[i] - m) * (v[i] - m);
  const float inv = float(1.0 / std::sqrt(s2 / double(n) + 1e-5)), mf = float(m);
  for (int64_t i = 0; i < n; ++i) {
    v[i] = (v[i] - mf) * inv;
    if (!w.empty()) v[i] = v[i] * w[size_t(i)] + b[size_t(i)];
  }
}

// y[r][:] = b + Σ_i x[r][i]·Wt[i][:] (W stored transposed, [in][out]), GEMM micro-kernel
// style: a tile of 4 rows × 16 outputs stays in registers while i runs over the inputs, so
// each weight is loaded once per 4 rows (a 6-row tile measured slower here) and no partial sums go through memory.
OTQL_KERNEL void dense_body(const FastLayer& L, const float* x, int64_t rows, float* y) {
  const int64_t in = L.in, out = L.out;
  const float* b = L.b.data();
  constexpr int64_t kJ = 16, kR = 4;  // a register tile of 4 rows x 16 outputs (8 AVX2 registers)
  for (int64_t r = 0; r < rows; r += kR) {
    const int64_t nr = std::min<int64_t>(kR, rows - r);
    const float* xr[kR];
    for (int64_t q = 0; q < kR; ++q) xr[q] = x + (r + std::min(q, nr - 1)) * in;  // pad by repeating a row
    int64_t j0 = 0;
    for (; j0 + kJ <= out; j0 += kJ) {
      float acc[kR][kJ];
      for (int64_t q = 0; q < kR; ++q)
        for (int64_t j = 0; j < kJ; ++j) acc[q][j] = b[j0 + j];
      for (int64_t i = 0; i < in; ++i) {
        const float* w = L.w.data() + i * out + j0;
        const float a0 = xr[0][i], a1 = xr[1][i], a2 = xr[2][i], a3 = xr[3][i];
#pragma omp simd
        for (int64_t j = 0; j < kJ; ++j) {
          acc[0][j] += a0 * w[j];
          acc[1][j] += a1 * w[j];
          acc[2][j] += a2 * w[j];
          acc[3][j] += a3 * w[j];
        }
      }
      for (int64_t q = 0; q < nr; ++q) std::copy(acc[q], acc[q] + kJ, y + (r + q) * out + j0);
    }
    for (; j0 < out; ++j0)  // remainder outputs
      for (int64_t q = 0; q < nr; ++q) {
        float a = b[j0];
        for (int64_t i = 0; i < in; ++i) a += xr[q][i] * L.w[size_t(i * out + j0)];
        y[(r + q) * out + j0] = a;
      }
  }
}

#if defined(__x86_64__) && defined(__GNUC__)
__attribute__((target("avx2,fma"))) void dense_avx2(const FastLayer& L, const float* x, int64_t rows, float* y) {
  dense_body(L, x, rows, y);
}
__attribute__((target("avx2,fma"))) void activate_avx2(float* v, int64_t n, int code) { activate_body(v, n, code); }
const bool kHasAvx2 = __builtin_cpu_supports("avx2") && __builtin_cpu_supports("fma");
#else
const bool kHasAvx2 = false;
void dense_avx2(const FastLayer& L, const float* x, int64_t rows, float* y) { dense_body(L, x, rows, y); }
void activate_avx2(float* v, int64_t n, int code) { activate_body(v, n, code); }
#endif

void dense(const FastLayer& L, const float* x, int64_t rows, float* y) {
  if (kHasAvx2) dense_avx2(L, x, rows, y);
  else dense_body(L, x, rows, y);
}
void activate(float* v, int64_t n, int code) {
  if (kHasAvx2) activate_avx2(v, n, code);
  else activate_body(v, n, code);
}

}  // namespace

FastMLP FastMLP::from_mlp(MLPImpl& mlp, const std::string& activation) {
  FastMLP f;
  const int act = activation_code(activation);
  for (const auto& child : mlp.children().front()->children()) {  // the Sequential's modules
    if (auto* lin = child->as<torch::nn::Linear>()) {
      FastLayer L;
      L.out = lin->weight.size(0), L.in = lin->weight.size(1);
      L.w = to_vec(lin->weight.t()), L.b = to_vec(lin->bias);  // [in][out]
      f.layers_.push_back(std::move(L));
    } else if (auto* ln = child->as<torch::nn::LayerNorm>()) {
      f.layers_.back().layer_norm = true;
      if (ln->options.elementwise_affine()) f.layers_.back().ln_w = to_vec(ln->weight), f.layers_.back().ln_b = to_vec(ln->bias);
    } else {
      f.layers_.back().activation = act;  // the activation module after a hidden Linear
    }
  }
  return f;
}

FastMLP FastMLP::from_critic_head(CriticEnsembleImpl& critic, int64_t k, const std::string& activation,
                                  bool layer_norm) {
  FastMLP f;
  const int act = activation_code(activation);
  const auto children = critic.children();
  for (size_t l = 0; l < children.size(); ++l) {
    auto* el = children[l]->as<EnsembleLinearImpl>();
    FastLayer L;
    L.in = el->weight.size(1), L.out = el->weight.size(2);
    L.w = to_vec(el->weight[k]);  // [in][out]
    L.b = to_vec(el->bias[k].reshape({-1}));
    if (l + 1 < children.size()) L.activation = act, L.layer_norm = layer_norm;
    f.layers_.push_back(std::move(L));
  }
  return f;
}

void FastMLP::forward(const float* x, int64_t rows, float* y, std::vector<float>& scratch) const {
  int64_t widest = 0;
  for (const auto& L : layers_) widest = std::max(widest, L.out);
  scratch.resize(size_t(2 * rows * widest));
  float *a = scratch.data(), *b = a + rows * widest;
  const float* cur = x;
  for (size_t l = 0; l < layers_.size(); ++l) {
    const auto& L = layers_[l];
    float* dst = l + 1 == layers_.size() ? y : (cur == a ? b : a);
    dense(L, cur, rows, dst);
    if (L.activation) activate(dst, rows * L.out, L.activation);
    if (L.layer_norm)
      for (int64_t r = 0; r < rows; ++r) layer_norm(dst + r * L.out, L.out, L.ln_w, L.ln_b);
    cur = dst;
  }
}

FastBestOfN::FastBestOfN(VectorFieldImpl& field, const std::string& flow_activation, CriticEnsembleImpl& critic,
                         const std::string& critic_activation, bool critic_layer_norm, int64_t nfe, bool clip,
                         double clip_value)
    : x_dim_(field.x_dim()), cond_dim_(field.cond_dim()), nfe_(nfe), clip_(clip), clip_value_(float(clip_value)) {
  for (const auto& item : field.named_buffers(false))
    if (item.key() == "freqs") freqs_ = to_vec(item.value());
  fourier_ = field.mlp_options().in != x_dim_ + 1 + cond_dim_;
  time_dim_ = fourier_ ? int64_t(2 * freqs_.size()) : 1;
  for (const auto& child : field.named_children())
    if (child.key() == "mlp") field_ = FastMLP::from_mlp(*child.value()->as<MLPImpl>(), flow_activation);
  for (int64_t k = 0; k < critic.num_critics(); ++k)
    heads_.push_back(FastMLP::from_critic_head(critic, k, critic_activation, critic_layer_norm));
}

torch::Tensor FastBestOfN::sample(const torch::Tensor& c, int64_t n) {
  const int64_t B = c.size(0), R = B * n, D = x_dim_, dc = cond_dim_, din = D + time_dim_ + dc;
  auto z = torch::randn({R, D});  // the same draw as the LibTorch path's policy->sample
  auto cc = c.contiguous();
  const float* cp = cc.data_ptr<float>();
  std::vector<float> x(z.data_ptr<float>(), z.data_ptr<float>() + R * D);
  in_.resize(size_t(R * din)), v_.resize(size_t(R * D));
  const float dt = 1.f / float(nfe_);
  for (int64_t k = 0; k < nfe_; ++k) {
    const float t = float(k) * dt;
    for (int64_t r = 0; r < R; ++r) {  // the field's input [x, time features, condition]
      float* row = in_.data() + r * din;
      std::copy(x.begin() + r * D, x.begin() + (r + 1) * D, row);
      if (fourier_) {
        const int64_t h = int64_t(freqs_.size());
        for (int64_t f = 0; f < h; ++f) row[D + f] = std::sin(t * freqs_[size_t(f)]);
        for (int64_t f = 0; f < h; ++f) row[D + h + f] = std::cos(t * freqs_[size_t(f)]);
      } else {
        row[D] = t;
      }
      std::copy(cp + (r / n) * dc, cp + (r / n + 1) * dc, row + D + time_dim_);
    }
    field_.forward(in_.data(), R, v_.data(), scratch_);
    for (int64_t i = 0; i < R * D; ++i) x[size_t(i)] += dt * v_[size_t(i)];
  }
  if (clip_)
    for (auto& v : x) v = std::clamp(v, -clip_value_, clip_value_);
  auto out = torch::empty({B, D});
  float* op = out.data_ptr<float>();
  if (n == 1) {
    std::copy(x.begin(), x.end(), op);
    return out;
  }
  // Rank the candidates by mean_k Q_k(s, a) on [s, a].
  cin_.resize(size_t(R * (dc + D))), q_.assign(size_t(R), 0.f);
  for (int64_t r = 0; r < R; ++r) {
    std::copy(cp + (r / n) * dc, cp + (r / n + 1) * dc, cin_.data() + r * (dc + D));
    std::copy(x.begin() + r * D, x.begin() + (r + 1) * D, cin_.data() + r * (dc + D) + dc);
  }
  std::vector<float> qk(static_cast<size_t>(R));
  for (const auto& head : heads_) {
    head.forward(cin_.data(), R, qk.data(), scratch_);
    for (int64_t r = 0; r < R; ++r) q_[size_t(r)] += qk[size_t(r)];
  }
  for (int64_t b = 0; b < B; ++b) {
    int64_t best = 0;
    for (int64_t j = 1; j < n; ++j)
      if (q_[size_t(b * n + j)] > q_[size_t(b * n + best)]) best = j;
    std::copy(x.begin() + (b * n + best) * D, x.begin() + (b * n + best + 1) * D, op + b * D);
  }
  return out;
}

}  // namespace otql
