#include "otql/nn/fused_adam.h"

#include <ATen/Parallel.h>
#include <immintrin.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <string>
#include <type_traits>

namespace otql {

namespace {

constexpr int64_t kGroup = 16;    // elements per group: one AVX-512 vector, two AVX2 vectors
constexpr size_t kMaxParts = 64;  // gradient parts (row blocks = threads) the pass takes

struct AdamScalars {
  float b1, c1, b2, c2, s2, eps, neg_step;  // β1, 1−β1, β2, 1−β2, √(1−β2^t), ε, −lr/(1−β1^t)
};

// One parameter's arrays for the pass; parts are the blocks' gradients of this parameter.
struct AdamSegment {
  float *p, *m, *v, *g;
  std::vector<const float*> parts;
  int64_t n;
};

// 16 elements: g = Σ parts (block order), then Adam. The same arithmetic in each variant;
// the caller passes full groups only (the tail is padded), so an element's result does not
// depend on where a thread's range begins.
void group_generic(size_t nparts, const AdamScalars& k, const float* const* parts, float* p, float* m, float* v,
                   float* g) {
  for (int64_t i = 0; i < kGroup; ++i) {
    float gi = parts[0][i];
    for (size_t b = 1; b < nparts; ++b) gi += parts[b][i];
    const float mi = m[i] * k.b1 + gi * k.c1;
    const float vi = v[i] * k.b2 + (gi * k.c2) * gi;
    const float denom = std::sqrt(vi) / k.s2 + k.eps;
    p[i] = p[i] + k.neg_step * (mi / denom);
    m[i] = mi, v[i] = vi, g[i] = gi;
  }
}

#if defined(__x86_64__) || defined(__i386__)
__attribute__((target("avx512f"))) void group_avx512(size_t nparts, const AdamScalars& k, const float* const* parts,
                                                     float* p, float* m, float* v, float* g) {
  __m512 gi = _mm512_loadu_ps(parts[0]);
  for (size_t b = 1; b < nparts; ++b) gi = _mm512_add_ps(gi, _mm512_loadu_ps(parts[b]));
  const __m512 mi = _mm512_add_ps(_mm512_mul_ps(_mm512_loadu_ps(m), _mm512_set1_ps(k.b1)),
                                  _mm512_mul_ps(gi, _mm512_set1_ps(k.c1)));
  const __m512 vi = _mm512_add_ps(_mm512_mul_ps(_mm512_loadu_ps(v), _mm512_set1_ps(k.b2)),
                                  _mm512_mul_ps(_mm512_mul_ps(gi, _mm512_set1_ps(k.c2)), gi));
  const __m512 denom = _mm512_add_ps(_mm512_div_ps(_mm512_mask_sqrt_ps(vi, __mmask16(0xFFFF), vi), _mm512_set1_ps(k.s2)), _mm512_set1_ps(k.eps));
  _mm512_storeu_ps(p, _mm512_add_ps(_mm512_loadu_ps(p), _mm512_mul_ps(_mm512_set1_ps(k.neg_step), _mm512_div_ps(mi, denom))));
  _mm512_storeu_ps(m, mi);
  _mm512_storeu_ps(v, vi);
  _mm512_storeu_ps(g, gi);
}

__attribute__((target("avx2"))) void group_avx2(size_t nparts, const AdamScalars& k, const float* const* parts,
                                                float* p, float* m, float* v, float* g) {
  for (int64_t h = 0; h < kGroup; h += 8) {
    __m256 gi = _mm256_loadu_ps(parts[0] + h);
    for (size_t b = 1; b < nparts; ++b) gi = _mm256_add_ps(gi, _mm256_loadu_ps(parts[b] + h));
    const __m256 mi = _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(m + h), _mm256_set1_ps(k.b1)),
                                    _mm256_mul_ps(gi, _mm256_set1_ps(k.c1)));
    const __m256 vi = _mm256_add_ps(_mm256_mul_ps(_mm256_loadu_ps(v + h), _mm256_set1_ps(k.b2)),
                                    _mm256_mul_ps(_mm256_mul_ps(gi, _mm256_set1_ps(k.c2)), gi));
    const __m256 denom =
        _mm256_add_ps(_mm256_div_ps(_mm256_sqrt_ps(vi), _mm256_set1_ps(k.s2)), _mm256_set1_ps(k.eps));
    _mm256_storeu_ps(p + h, _mm256_add_ps(_mm256_loadu_ps(p + h),
                                          _mm256_mul_ps(_mm256_set1_ps(k.neg_step), _mm256_div_ps(mi, denom))));
    _mm256_storeu_ps(m + h, mi);
    _mm256_storeu_ps(v + h, vi);
    _mm256_storeu_ps(g + h, gi);
  }
}
#endif

using GroupFn = void (*)(size_t, const AdamScalars&, const float* const*, float*, float*, float*, float*);

GroupFn pick_group_fn() {
#if defined(__x86_64__) || defined(__i386__)
  if (__builtin_cpu_supports("avx512f")) return group_avx512;
  if (__builtin_cpu_supports("avx2")) return group_avx2;
#endif
  return group_generic;
}

// Elements [off, off + 16) of a segment; a group past the end runs on a padded copy.
void run_group(GroupFn fn, const AdamSegment& s, int64_t off, const AdamScalars& k) {
  const size_t np = s.parts.size();
  const float* parts[kMaxParts] = {};
  if (off + kGroup <= s.n) {
    for (size_t b = 0; b < np; ++b) parts[b] = s.parts[b] + off;
    fn(np, k, parts, s.p + off, s.m + off, s.v + off, s.g + off);
    return;
  }
  const int64_t len = s.n - off;
  float pad[kGroup * (kMaxParts + 4)] = {};
  float *p = pad, *m = p + kGroup, *v = m + kGroup, *g = v + kGroup;
  std::copy_n(s.p + off, len, p), std::copy_n(s.m + off, len, m), std::copy_n(s.v + off, len, v);
  for (size_t b = 0; b < np; ++b) {
    float* q = g + kGroup * int64_t(b + 1);
    std::copy_n(s.parts[b] + off, len, q);
    parts[b] = q;
  }
  fn(np, k, parts, p, m, v, g);
  std::copy_n(p, len, s.p + off), std::copy_n(m, len, s.m + off), std::copy_n(v, len, s.v + off);
  std::copy_n(g, len, s.g + off);
}

// The optimizer state's key for a parameter: a string of the TensorImpl address in
// LibTorch 1.13, the address itself in 2.x.
template <class Map>
typename Map::key_type state_key(const Map&, const torch::Tensor& p) {
  using Key = typename Map::key_type;
  if constexpr (std::is_same_v<Key, std::string>) {
    std::ostringstream s;  // what c10::guts::to_string(p.unsafeGetTensorImpl()) writes
    s << p.unsafeGetTensorImpl();
    return s.str();
  } else {
    return static_cast<Key>(p.unsafeGetTensorImpl());
  }
}

bool usable(const torch::Tensor& t, const torch::Tensor& like) {
  return t.defined() && t.device().is_cpu() && t.scalar_type() == torch::kFloat && t.is_contiguous() &&
         t.sizes() == like.sizes();
}

}  // namespace

bool fused_adam_step(torch::optim::Optimizer& opt, const std::vector<torch::Tensor>& params,
                     const std::vector<std::vector<torch::Tensor>>& parts) {
  auto* adam = dynamic_cast<torch::optim::Adam*>(&opt);
  if (!adam || parts.empty() || parts.size() > kMaxParts) return false;
  // Which group (options) each parameter belongs to.
  std::vector<const torch::optim::AdamOptions*> options(params.size(), nullptr);
  for (const auto& group : adam->param_groups()) {
    const auto& o = static_cast<const torch::optim::AdamOptions&>(group.options());
    for (const auto& q : group.params())
      for (size_t i = 0; i < params.size(); ++i)
        if (params[i].unsafeGetTensorImpl() == q.unsafeGetTensorImpl()) options[i] = &o;
  }
  // Check everything before changing anything.
  for (size_t i = 0; i < params.size(); ++i) {
    const auto& p = params[i];
    if (!p.requires_grad() && !p.grad().defined()) continue;  // frozen: Adam would skip it too
    if (!options[i] || options[i]->weight_decay() != 0 || options[i]->amsgrad() || !usable(p, p)) return false;
    if (p.grad().defined() && !usable(p.grad(), p)) return false;
    for (const auto& block : parts)
      if (block.size() != params.size() || !usable(block[i], p)) return false;
  }
  auto& state = adam->state();
  std::vector<AdamSegment> segments;
  std::vector<AdamScalars> scalars;
  for (size_t i = 0; i < params.size(); ++i) {
    auto p = params[i];
    if (!p.requires_grad() && !p.grad().defined()) continue;
    const auto key = state_key(state, p);
    auto it = state.find(key);
    if (it == state.end()) {  // as Adam::step creates it
      auto s = std::make_unique<torch::optim::AdamParamState>();
      s->step(0);
      s->exp_avg(torch::zeros_like(p, torch::MemoryFormat::Preserve));
      s->exp_avg_sq(torch::zeros_like(p, torch::MemoryFormat::Preserve));
      it = state.emplace(key, std::move(s)).first;
    }
    auto& s = static_cast<torch::optim::AdamParamState&>(*it->second);
    s.step(s.step() + 1);
    const auto& o = *options[i];
    const double beta1 = std::get<0>(o.betas()), beta2 = std::get<1>(o.betas());
    const double bias1 = 1 - std::pow(beta1, double(s.step())), bias2 = 1 - std::pow(beta2, double(s.step()));
    scalars.push_back({float(beta1), float(1 - beta1), float(beta2), float(1 - beta2), float(std::sqrt(bias2)),
                       float(o.eps()), float(-(o.lr() / bias1))});
    if (!p.grad().defined()) p.mutable_grad() = torch::empty_like(p, torch::MemoryFormat::Contiguous);
    AdamSegment seg{p.data_ptr<float>(), s.exp_avg().data_ptr<float>(), s.exp_avg_sq().data_ptr<float>(),
                    p.mutable_grad().data_ptr<float>(), {}, p.numel()};
    for (const auto& block : parts) seg.parts.push_back(block[i].data_ptr<float>());
    segments.push_back(std::move(seg));
    p.unsafeGetTensorImpl()->bump_version();  // as an in-place update would
  }
  // Groups of all segments in one index space, split over the threads (no gradient: the
  // parameters are updated in place, as the optimizer does under its own NoGradGuard).
  std::vector<int64_t> first(segments.size() + 1, 0);
  for (size_t j = 0; j < segments.size(); ++j)
    first[j + 1] = first[j] + (segments[j].n + kGroup - 1) / kGroup;
  const GroupFn fn = pick_group_fn();
  at::parallel_for(0, first.back(), 1024, [&](int64_t g0, int64_t g1) {
    size_t j = size_t(std::upper_bound(first.begin(), first.end(), g0) - first.begin()) - 1;
    for (int64_t gi = g0; gi < g1; ++gi) {
      while (gi >= first[j + 1]) ++j;
      run_group(fn, segments[j], (gi - first[j]) * kGroup, scalars[j]);
    }
  });
  return true;
}

}  // namespace otql
