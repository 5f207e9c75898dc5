#include "agents/vla.h"

#include <algorithm>
#include <stdexcept>

namespace otql {

int64_t vla_feature_dim(const VLABackbone& b) { return (b.tokens() + 1) * b.token_dim(); }

namespace {
uint64_t fnv(const uint8_t* p, size_t n, uint64_t h = 1469598103934665603ull) {
  for (size_t k = 0; k < n; ++k) h = (h ^ p[k]) * 1099511628211ull;
  return h;
}
}  // namespace

VLAAgent::VLAAgent(std::unique_ptr<Agent> inner, std::shared_ptr<const VLABackbone> backbone, const AgentContext& ctx,
                   const VLAConfig& cfg, const std::string& instruction, bool next_features)
    : inner_(std::move(inner)), backbone_(std::move(backbone)), cfg_(cfg), device_(ctx.device),
      next_features_(next_features) {
  if (cfg.cache_features && cfg.augment_pad > 0)
    throw std::invalid_argument("vla.cache_features: cached features need vla.augment_pad: 0 (shifted frames differ "
                                "every step)");
  if (ctx.obs_dim > backbone_->token_dim())
    throw std::invalid_argument("vla.backbone: " + backbone_->path() + ": the raw-state token holds " +
                                std::to_string(backbone_->token_dim()) + " values; the task's state has " +
                                std::to_string(ctx.obs_dim));
  const auto ids = backbone_->vocab().encode(instruction, backbone_->max_words());
  words_ = torch::tensor(ids, torch::kLong).view({1, -1}).to(device_);
  // The checkpointed module: the wrapped model's own parameters, buffers and children under
  // their names (a VLA flow_bc checkpoint is still a flow_bc checkpoint for base_checkpoint),
  // plus the state statistics and the backbone file's checksum.
  module_ = std::make_shared<torch::nn::Module>("VLAModel");
  auto& m = inner_->model();
  for (const auto& kv : m.named_parameters(false)) module_->register_parameter(kv.key(), kv.value());
  for (const auto& kv : m.named_buffers(false)) module_->register_buffer(kv.key(), kv.value());
  for (const auto& kv : m.named_children()) module_->register_module(kv.key(), kv.value());
  state_mean_ = module_->register_buffer("vla_state_mean", torch::tensor(ctx.obs_mean).view({1, -1}).to(device_));
  state_std_ = module_->register_buffer("vla_state_std", torch::tensor(ctx.obs_std).view({1, -1}).to(device_));
  checksum_ = module_->register_buffer("vla_backbone_checksum", torch::tensor(backbone_->checksum()));
}

void VLAAgent::check_backbone() const {
  const int64_t saved = checksum_.item<int64_t>();
  if (saved != backbone_->checksum())
    throw std::invalid_argument("vla.backbone: " + backbone_->path() +
                                ": the checkpoint was trained on another backbone file (checksum " +
                                std::to_string(saved) + ", this file " + std::to_string(backbone_->checksum()) + ")");
}

torch::Tensor VLAAgent::compute(const torch::Tensor& s, const torch::Tensor& images, bool augment,
                                const torch::Tensor& words) {
  const int64_t B = s.size(0), d = backbone_->token_dim();
  // Shifted frames go in as floats; plain ones as uint8, which the backbone converts itself
  // (and, at acting batch sizes, runs through its fused forward).
  auto img = augment ? random_shift(frames_to_float(images, backbone_->cameras(), backbone_->image_size()), cfg_.augment_pad)
                     : images;
  const auto w = words.defined() ? words.to(device_) : words_.expand({B, words_.size(1)});
  auto prefix = backbone_->forward(img, w, s);  // [B, T, d], no gradient
  auto raw = torch::zeros({B, 1, d}, s.options());
  raw.narrow(2, 0, s.size(1)).copy_(s.unsqueeze(1));
  return torch::cat({prefix, raw}, 1).reshape({B, -1});
}

torch::Tensor VLAAgent::features(const torch::Tensor& obs, const torch::Tensor& images, bool train) {
  TORCH_CHECK(images.defined() && images.scalar_type() == torch::kUInt8 && images.size(0) == obs.size(0),
              "VLA agent: uint8 frames for every observation expected (obs_mode: pixels)");
  torch::NoGradGuard g;
  auto s = (obs.to(device_) - state_mean_) / state_std_;
  if (!train || !cfg_.cache_features) return compute(s, images.to(device_), train && cfg_.augment_pad > 0);
  // The cache: one row per distinct (frames, state), keyed by a hash of their bytes.
  const int64_t B = obs.size(0), F = vla_feature_dim(*backbone_);
  auto img = images.to(torch::kCPU).contiguous();
  auto st = obs.to(torch::kCPU, torch::kFloat).contiguous();
  const int64_t ib = img.size(1), sb = st.size(1) * int64_t(sizeof(float));
  std::vector<uint64_t> keys(static_cast<size_t>(B));
  std::vector<int64_t> miss;
  for (int64_t b = 0; b < B; ++b) {
    keys[size_t(b)] = fnv(reinterpret_cast<const uint8_t*>(st.data_ptr<float>() + b * st.size(1)), size_t(sb),
                          fnv(img.data_ptr<uint8_t>() + b * ib, size_t(ib)));
    if (!cache_index_.count(keys[size_t(b)])) miss.push_back(b);
  }
  torch::Tensor fresh;
  if (!miss.empty()) {
    auto idx = torch::tensor(miss, torch::kLong).to(device_);
    fresh = compute(s.index_select(0, idx), images.to(device_).index_select(0, idx), false).to(torch::kCPU).contiguous();
  }
  auto out = torch::empty({B, F}, torch::kFloat);
  size_t m = 0;
  for (int64_t b = 0; b < B; ++b) {
    float* dst = out.data_ptr<float>() + b * F;
    const auto it = cache_index_.find(keys[size_t(b)]);
    if (it != cache_index_.end() && !(m < miss.size() && miss[m] == b)) {
      std::copy_n(cache_rows_.data() + it->second * F, F, dst);
      ++hits_;
      continue;
    }
    const float* src = fresh.data_ptr<float>() + int64_t(m) * F;
    std::copy_n(src, F, dst);
    if (int64_t(cache_index_.size()) < cfg_.cache_capacity && !cache_index_.count(keys[size_t(b)])) {
      cache_index_[keys[size_t(b)]] = int64_t(cache_rows_.size()) / F;
      cache_rows_.insert(cache_rows_.end(), src, src + F);
    }
    ++m;
  }
  return out.to(device_);
}

Metrics VLAAgent::update(const ChunkBatch& batch) {
  check_backbone();
  ChunkBatch b = batch;
  b.obs = features(batch.obs, batch.images, true);
  b.next_obs = next_features_ ? features(batch.next_obs, batch.next_images, true) : b.obs;
  b.images = torch::Tensor(), b.next_images = torch::Tensor();
  return inner_->update(b);
}

torch::Tensor VLAAgent::act(const torch::Tensor&) {
  throw std::invalid_argument("a VLA policy (vla.backbone) reads the cameras' frames: set obs_mode: pixels");
}

torch::Tensor VLAAgent::act_with_images(const torch::Tensor& obs, const torch::Tensor& images) {
  check_backbone();
  return inner_->act(features(obs, images, false));
}

torch::Tensor VLAAgent::act_with_images_from_noise(const torch::Tensor& obs, const torch::Tensor& images,
                                                   const torch::Tensor& noise, const torch::Tensor& words) {
  check_backbone();
  TORCH_CHECK(images.defined() && images.scalar_type() == torch::kUInt8 && images.size(0) == obs.size(0),
              "VLA agent: uint8 frames for every observation expected");
  TORCH_CHECK(!words.defined() || (words.dim() == 2 && words.size(0) == obs.size(0)),
              "VLA agent: one row of word ids per observation expected");
  torch::NoGradGuard g;
  const auto s = (obs.to(device_) - state_mean_) / state_std_;
  return inner_->act_from_noise(compute(s, images.to(device_), false, words), noise.to(device_));
}

torch::Tensor VLAAgent::encode_instructions(const std::vector<std::string>& instructions) const {
  const int64_t B = int64_t(instructions.size()), W = words_.size(1);
  auto out = words_.to(torch::kCPU).expand({B, W}).clone();
  for (int64_t i = 0; i < B; ++i)
    if (!instructions[size_t(i)].empty())
      out[i].copy_(torch::tensor(backbone_->vocab().encode(instructions[size_t(i)], backbone_->max_words()), torch::kLong));
  return out;
}

}  // namespace otql
