#include "otql/nn/vla_fast.h"

#include <torch/torch.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "otql/nn/vla_backbone.h"

namespace otql {

namespace {

std::vector<float> values(const torch::Tensor& t) {
  const auto c = t.detach().to(torch::kCPU, torch::kFloat).contiguous();
  return std::vector<float>(c.data_ptr<float>(), c.data_ptr<float>() + c.numel());
}

// One dense layer from torch's Linear layout (weight [out, in]).
FastMLP dense(const torch::Tensor& weight, const torch::Tensor& bias, int activation, FastIsa isa) {
  FastLayer L;
  L.out = weight.size(0), L.in = weight.size(1);
  L.w = values(weight.t()), L.b = values(bias), L.activation = activation;
  std::vector<FastLayer> v;
  v.push_back(std::move(L));
  return FastMLP::from_layers(std::move(v), isa);
}

// x ← LayerNorm(x) over each row of n values (eps 1e-5, as torch::nn::LayerNorm).
void layer_norm_rows(float* x, int64_t rows, int64_t n, const float* w, const float* b) {
  for (int64_t r = 0; r < rows; ++r, x += n) {
    float mean = 0, var = 0;
    for (int64_t i = 0; i < n; ++i) mean += x[i];
    mean /= float(n);
    for (int64_t i = 0; i < n; ++i) var += (x[i] - mean) * (x[i] - mean);
    const float inv = 1.0f / std::sqrt(var / float(n) + 1e-5f);
    for (int64_t i = 0; i < n; ++i) x[i] = (x[i] - mean) * inv * w[i] + b[i];
  }
}

}  // namespace

FastVLAEncoder::FastVLAEncoder(VLAEncoderImpl& enc, FastIsa isa) {
  const auto& c = enc.config();
  S_ = c.image_size, C_ = c.cameras, p_ = c.patch, d_ = c.d_model, heads_ = c.heads, W_ = c.max_words;
  state_dim_ = c.state_dim, P_ = (S_ / p_) * (S_ / p_), T_ = c.tokens();
  torch::NoGradGuard g;
  const auto params = enc.named_parameters(true);
  const auto get = [&](const std::string& k) {
    const auto* t = params.find(k);
    if (!t) throw std::logic_error("FastVLAEncoder: the encoder has no parameter '" + k + "'");
    return *t;
  };
  // The patch conv (k = stride = p) as a dense layer over each patch's (channel, ky, kx) values.
  patch_ = dense(get("patch.weight").reshape({d_, 3 * p_ * p_}), get("patch.bias"), 0, isa);
  state_ = dense(get("state.weight"), get("state.bias"), 0, isa);
  word_ = values(get("word.weight"));
  vocab_ = get("word.weight").size(0);
  image_pos_ = values(get("image_pos")), camera_ = values(get("camera")), word_pos_ = values(get("word_pos"));
  nw_ = values(get("norm.weight")), nb_ = values(get("norm.bias"));
  for (int64_t l = 0; l < c.layers; ++l) {
    const std::string k = "layer" + std::to_string(l) + ".";
    Layer L;
    L.qkv = dense(get(k + "self_attn.in_proj_weight"), get(k + "self_attn.in_proj_bias"), 0, isa);
    L.out = dense(get(k + "self_attn.out_proj.weight"), get(k + "self_attn.out_proj.bias"), 0, isa);
    L.ff1 = dense(get(k + "linear1.weight"), get(k + "linear1.bias"), 2, isa);  // ReLU
    L.ff2 = dense(get(k + "linear2.weight"), get(k + "linear2.bias"), 0, isa);
    L.n1w = values(get(k + "norm1.weight")), L.n1b = values(get(k + "norm1.bias"));
    L.n2w = values(get(k + "norm2.weight")), L.n2b = values(get(k + "norm2.bias"));
    layers_.push_back(std::move(L));
  }
}

void FastVLAEncoder::forward(const uint8_t* frames, const int64_t* words, const float* state, int64_t B,
                             float* out) const {
  const int64_t d = d_, T = T_, pp = 3 * p_ * p_, G = S_ / p_, dh = d / heads_;
  const float scale = 1.0f / std::sqrt(float(dh));
  x_.resize(size_t(T * d)), a_.resize(size_t(T * 4 * d)), b_.resize(size_t(T * d));
  qkv_.resize(size_t(T * 3 * d)), att_.resize(size_t(T * d)), scores_.resize(size_t(T));
  std::vector<float>& patches = patches_;
  patches.resize(size_t(C_ * P_ * pp));
  masked_.resize(static_cast<size_t>(T));
  std::vector<uint8_t>& masked = masked_;
  for (int64_t b = 0; b < B; ++b) {
    const uint8_t* fb = frames + b * C_ * S_ * S_ * 3;
    // Image tokens: each patch's values in the conv weight's (channel, ky, kx) order, in
    // [−0.5, 0.5] as frames_to_float gives them.
    for (int64_t cam = 0; cam < C_; ++cam)
      for (int64_t gy = 0; gy < G; ++gy)
        for (int64_t gx = 0; gx < G; ++gx) {
          float* dst = patches.data() + ((cam * P_) + gy * G + gx) * pp;
          for (int64_t ch = 0; ch < 3; ++ch)
            for (int64_t ky = 0; ky < p_; ++ky)
              for (int64_t kx = 0; kx < p_; ++kx) {
                const int64_t y = gy * p_ + ky, xx = gx * p_ + kx;
                *dst++ = float(fb[((cam * S_ + y) * S_ + xx) * 3 + ch]) / 255.0f - 0.5f;
              }
        }
    float* x = x_.data();
    patch_.forward(patches.data(), C_ * P_, x, ws_);
    for (int64_t cam = 0; cam < C_; ++cam)
      for (int64_t q = 0; q < P_; ++q)
        for (int64_t i = 0; i < d; ++i) x[(cam * P_ + q) * d + i] += image_pos_[size_t(q * d + i)] + camera_[size_t(cam * d + i)];
    // Language tokens, then the state token.
    const int64_t* wb = words + b * W_;
    for (int64_t w = 0; w < W_; ++w) {
      const int64_t id = std::clamp<int64_t>(wb[w], 0, vocab_ - 1);
      float* dst = x + (C_ * P_ + w) * d;
      for (int64_t i = 0; i < d; ++i) dst[i] = word_[size_t(id * d + i)] + word_pos_[size_t(w * d + i)];
    }
    state_.forward(state + b * state_dim_, 1, x + (T - 1) * d, ws_);
    std::fill(masked.begin(), masked.end(), uint8_t(0));
    for (int64_t w = 0; w < W_; ++w) masked[size_t(C_ * P_ + w)] = wb[w] == Vocabulary::kPad;
    // Post-norm encoder layers: x = norm1(x + SA(x)); x = norm2(x + FF(x)).
    for (const auto& L : layers_) {
      L.qkv.forward(x, T, qkv_.data(), ws_);
      for (int64_t h = 0; h < heads_; ++h)
        for (int64_t t = 0; t < T; ++t) {
          const float* q = qkv_.data() + t * 3 * d + h * dh;
          float mx = -INFINITY;
          for (int64_t s = 0; s < T; ++s) {
            if (masked[size_t(s)]) { scores_[size_t(s)] = -INFINITY; continue; }
            const float* k = qkv_.data() + s * 3 * d + d + h * dh;
            float dot = 0;
            for (int64_t i = 0; i < dh; ++i) dot += q[i] * k[i];
            scores_[size_t(s)] = dot * scale;
            mx = std::max(mx, scores_[size_t(s)]);
          }
          float sum = 0;
          for (int64_t s = 0; s < T; ++s) {
            const float e = masked[size_t(s)] ? 0.f : std::exp(scores_[size_t(s)] - mx);
            scores_[size_t(s)] = e, sum += e;
          }
          float* o = att_.data() + t * d + h * dh;
          std::fill(o, o + dh, 0.f);
          for (int64_t s = 0; s < T; ++s) {
            if (scores_[size_t(s)] == 0.f) continue;
            const float wgt = scores_[size_t(s)] / sum;
            const float* v = qkv_.data() + s * 3 * d + 2 * d + h * dh;
            for (int64_t i = 0; i < dh; ++i) o[i] += wgt * v[i];
          }
        }
      L.out.forward(att_.data(), T, b_.data(), ws_);
      for (int64_t i = 0; i < T * d; ++i) x[i] += b_[size_t(i)];
      layer_norm_rows(x, T, d, L.n1w.data(), L.n1b.data());
      L.ff1.forward(x, T, a_.data(), ws_);
      L.ff2.forward(a_.data(), T, b_.data(), ws_);
      for (int64_t i = 0; i < T * d; ++i) x[i] += b_[size_t(i)];
      layer_norm_rows(x, T, d, L.n2w.data(), L.n2b.data());
    }
    layer_norm_rows(x, T, d, nw_.data(), nb_.data());
    std::copy(x, x + T * d, out + b * T * d);
  }
}

}  // namespace otql
