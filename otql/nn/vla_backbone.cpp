#include "otql/nn/vla_backbone.h"

#include <torch/script.h>

#include <algorithm>
#include <cctype>
#include <fstream>
#include <set>
#include <sstream>
#include <stdexcept>

#include "otql/nn/vla_fast.h"

#include "otql/core/files.h"

namespace otql {

// ---- vocabulary ---------------------------------------------------------------------------

Vocabulary::Vocabulary(std::vector<std::string> words) : words_(std::move(words)) {}

std::vector<std::string> Vocabulary::split(const std::string& s) {
  std::vector<std::string> out;
  std::string w;
  for (char ch : s) {
    const auto c = static_cast<unsigned char>(ch);
    if (std::isalnum(c)) {
      w.push_back(char(std::tolower(c)));
    } else if (!w.empty()) {
      out.push_back(w);
      w.clear();
    }
  }
  if (!w.empty()) out.push_back(w);
  return out;
}

Vocabulary Vocabulary::from_sentences(const std::vector<std::string>& sentences) {
  std::set<std::string> all;
  for (const auto& s : sentences)
    for (auto& w : split(s)) all.insert(w);
  return Vocabulary(std::vector<std::string>(all.begin(), all.end()));
}

std::vector<int64_t> Vocabulary::encode(const std::string& sentence, int64_t max_len) const {
  std::vector<int64_t> ids(size_t(max_len), kPad);
  const auto words = split(sentence);
  for (size_t k = 0; k < words.size() && int64_t(k) < max_len; ++k) {
    const auto it = std::find(words_.begin(), words_.end(), words[k]);
    ids[k] = it == words_.end() ? kUnk : 2 + int64_t(it - words_.begin());
  }
  return ids;
}

// ---- images -------------------------------------------------------------------------------

torch::Tensor frames_to_float(const torch::Tensor& frames, int64_t cameras, int64_t S) {
  TORCH_CHECK(frames.dim() == 2 && frames.size(1) == cameras * S * S * 3, "frames of ", cameras * S * S * 3,
              " bytes per row expected, got ", frames.sizes());
  const int64_t B = frames.size(0);
  return frames.view({B, cameras, S, S, 3}).permute({0, 1, 4, 2, 3}).to(torch::kFloat).div(255.0).sub(0.5);
}

torch::Tensor random_shift(const torch::Tensor& images, int64_t pad) {
  if (pad <= 0) return images;
  const auto sizes = images.sizes().vec();  // [..., 3, S, S]
  const int64_t S = sizes.back(), C = sizes[sizes.size() - 3];
  auto flat = images.reshape({-1, C, S, S});
  namespace F = torch::nn::functional;
  auto padded = F::pad(flat, F::PadFuncOptions({pad, pad, pad, pad}).mode(torch::kReplicate));
  const int64_t n = flat.size(0);
  auto offsets = torch::randint(0, 2 * pad + 1, {n, 2}, torch::kLong);  // CPU generator: reproducible
  auto acc = offsets.accessor<int64_t, 2>();
  auto out = torch::empty_like(flat);
  for (int64_t i = 0; i < n; ++i)
    out[i].copy_(padded[i].narrow(1, acc[i][0], S).narrow(2, acc[i][1], S));
  return out.view(sizes);
}

// ---- the encoder --------------------------------------------------------------------------

VLAEncoderImpl::VLAEncoderImpl(const VLAEncoderConfig& cfg, int64_t vocab_size) : cfg_(cfg) {
  const int64_t d = cfg.d_model;
  if (cfg.patch < 1 || cfg.image_size % cfg.patch != 0)
    throw std::invalid_argument("encoder.patch: " + std::to_string(cfg.patch) + " does not divide image_size " +
                                std::to_string(cfg.image_size));
  if (d % cfg.heads != 0)
    throw std::invalid_argument("encoder.heads: " + std::to_string(cfg.heads) + " does not divide d_model " +
                                std::to_string(d));
  const int64_t P = (cfg.image_size / cfg.patch) * (cfg.image_size / cfg.patch);
  patch_ = register_module("patch", torch::nn::Conv2d(torch::nn::Conv2dOptions(3, d, cfg.patch).stride(cfg.patch)));
  word_ = register_module("word", torch::nn::Embedding(torch::nn::EmbeddingOptions(vocab_size, d)));
  state_ = register_module("state", torch::nn::Linear(cfg.state_dim, d));
  image_pos_ = register_parameter("image_pos", 0.02 * torch::randn({1, 1, P, d}));
  camera_ = register_parameter("camera", 0.02 * torch::randn({1, cfg.cameras, 1, d}));
  word_pos_ = register_parameter("word_pos", 0.02 * torch::randn({1, cfg.max_words, d}));
  for (int64_t l = 0; l < cfg.layers; ++l)
    layers_.push_back(register_module(
        "layer" + std::to_string(l),
        torch::nn::TransformerEncoderLayer(
            torch::nn::TransformerEncoderLayerOptions(d, cfg.heads).dim_feedforward(4 * d).dropout(0.0))));
  norm_ = register_module("norm", torch::nn::LayerNorm(torch::nn::LayerNormOptions({d})));
}

torch::Tensor VLAEncoderImpl::forward(const torch::Tensor& images, const torch::Tensor& words,
                                      const torch::Tensor& state) {
  const int64_t B = images.size(0), C = cfg_.cameras, S = cfg_.image_size, d = cfg_.d_model;
  auto p = patch_->forward(images.reshape({B * C, 3, S, S}));  // [B·C, d, S/p, S/p]
  p = p.flatten(2).transpose(1, 2).reshape({B, C, -1, d}) + image_pos_ + camera_;
  auto img = p.reshape({B, -1, d});
  auto w = word_->forward(words) + word_pos_;
  auto s = state_->forward(state).unsqueeze(1);
  auto x = torch::cat({img, w, s}, 1).transpose(0, 1);  // [T, B, d]: the layers' layout
  auto pad = torch::cat({torch::zeros({B, img.size(1)}, words.options().dtype(torch::kBool)), words.eq(Vocabulary::kPad),
                         torch::zeros({B, 1}, words.options().dtype(torch::kBool))},
                        1);
  for (auto& layer : layers_) x = layer->forward(x, {}, pad);
  return norm_->forward(x.transpose(0, 1));
}

// ---- files --------------------------------------------------------------------------------

namespace {
constexpr int64_t kFormat = 1;
torch::jit::Module& jit(const std::shared_ptr<void>& p) { return *static_cast<torch::jit::Module*>(p.get()); }

std::string last_line(const std::string& what) {
  auto end = what.find_last_not_of(" \n");
  if (end == std::string::npos) return what;
  const auto begin = what.rfind('\n', end);
  const size_t b = begin == std::string::npos ? 0 : begin + 1;
  return what.substr(b, end + 1 - b);
}

std::vector<int64_t> config_values(const VLAEncoderConfig& c) {
  return {c.image_size, c.cameras, c.patch, c.d_model, c.heads, c.layers, c.max_words, c.state_dim};
}
}  // namespace

void save_vla_backbone(const std::string& path, VLAEncoder& encoder, const Vocabulary& vocab) {
  torch::serialize::OutputArchive out;
  out.write("vla_format", torch::tensor(kFormat));
  out.write("vla_config", torch::tensor(config_values(encoder->config())));
  std::string joined;
  for (const auto& w : vocab.words()) joined += w + "\n";
  out.write("vla_vocab", torch::from_blob(joined.data(), {int64_t(joined.size())}, torch::kUInt8).clone());
  torch::serialize::OutputArchive enc;
  encoder->to(torch::kCPU);  // the file is device-independent (loaded on the CPU, moved on first use)
  encoder->save(enc);
  out.write("encoder", enc);
  std::ostringstream bytes;
  out.save_to(bytes);
  write_file_atomic(path, bytes.str());
}

int64_t file_checksum(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  uint64_t h = 1469598103934665603ull;
  char buf[1 << 16];
  while (in) {
    in.read(buf, sizeof buf);
    for (std::streamsize k = 0; k < in.gcount(); ++k) h = (h ^ uint8_t(buf[k])) * 1099511628211ull;
  }
  return int64_t(h);
}

VLABackbone::VLABackbone(const std::string& path, const VLAExpect& expect, const std::string& key)
    : path_(path), where_(key + ": " + path) {
  if (path.empty()) throw std::invalid_argument(key + ": no backbone file named");
  if (!std::ifstream(path).good()) throw std::invalid_argument(where_ + ": cannot open the file");
  torch::jit::Module m;
  try {
    m = torch::jit::load(path, torch::kCPU);
  } catch (const c10::Error& e) {
    throw std::invalid_argument(where_ + ": neither a backbone of `otql pretrain` nor a TorchScript module: " +
                                last_line(e.what_without_backtrace()));
  }
  checksum_ = file_checksum(path);
  if (m.find_method("forward")) {  // TorchScript: the attributes say what it reads
    auto int_attr = [&](const char* name) {
      if (!m.hasattr(name) || !m.attr(name).isInt())
        throw std::invalid_argument(where_ + ": the TorchScript module needs an int attribute '" + name + "'");
      return m.attr(name).toInt();
    };
    image_size_ = int_attr("image_size"), cameras_ = int_attr("cameras"), state_dim_ = int_attr("state_dim");
    max_words_ = int_attr("max_words");
    std::vector<std::string> words;
    if (m.hasattr("vocab")) {
      const auto v = m.attr("vocab");
      if (!v.isList()) throw std::invalid_argument(where_ + ": attribute 'vocab' must be a List[str]");
      for (const auto& w : v.toListRef()) words.push_back(w.toStringRef());
    }
    vocab_ = Vocabulary(words);
    m.eval();
    for (auto p : m.parameters()) p.requires_grad_(false);
    script_ = std::make_shared<torch::jit::Module>(m);
  } else {
    VLAEncoderConfig c;
    std::vector<std::string> words;
    try {
      torch::serialize::InputArchive in;
      in.load_from(path);
      torch::Tensor format, config, vocab;
      if (!in.try_read("vla_format", format) || format.item<int64_t>() != kFormat || !in.try_read("vla_config", config) ||
          !in.try_read("vla_vocab", vocab) || config.numel() != 8)
        throw std::invalid_argument(where_ + ": not a backbone file of `otql pretrain` (format " +
                                    std::to_string(kFormat) + ") nor a TorchScript module with forward()");
      const auto cv = config.to(torch::kLong);
      const auto* p = cv.data_ptr<int64_t>();
      c.image_size = p[0], c.cameras = p[1], c.patch = p[2], c.d_model = p[3], c.heads = p[4], c.layers = p[5];
      c.max_words = p[6], c.state_dim = p[7];
      std::string joined(reinterpret_cast<const char*>(vocab.data_ptr<uint8_t>()), size_t(vocab.numel()));
      std::istringstream ws(joined);
      for (std::string w; std::getline(ws, w);) words.push_back(w);
      native_ = VLAEncoder(c, int64_t(words.size()) + 2);
      torch::serialize::InputArchive enc;
      in.read("encoder", enc);
      native_->load(enc);
    } catch (const c10::Error& e) {
      throw std::invalid_argument(where_ + ": a damaged backbone file: " + last_line(e.what_without_backtrace()));
    }
    vocab_ = Vocabulary(words);
    image_size_ = c.image_size, cameras_ = c.cameras, state_dim_ = c.state_dim, max_words_ = c.max_words;
    native_->eval();
    for (auto& p : native_->parameters()) p.requires_grad_(false);
  }
  if (expect.image_size && expect.image_size != image_size_)
    throw std::invalid_argument(where_ + ": reads images of " + std::to_string(image_size_) + "x" +
                                std::to_string(image_size_) + "; the run's image_size is " +
                                std::to_string(expect.image_size));
  if (expect.cameras && expect.cameras != cameras_)
    throw std::invalid_argument(where_ + ": reads " + std::to_string(cameras_) + " camera(s); the run's cameras list " +
                                std::to_string(expect.cameras));
  if (expect.state_dim > state_dim_)
    throw std::invalid_argument(where_ + ": reads states of at most " + std::to_string(state_dim_) +
                                " values; the task's have " + std::to_string(expect.state_dim));
  // The probe: two rows of zeros must give [2, T, d] float32.
  torch::Tensor out;
  try {
    out = run(torch::zeros({2, cameras_, 3, image_size_, image_size_}),
              torch::zeros({2, max_words_}, torch::kLong), torch::zeros({2, state_dim_}));
  } catch (const std::exception& e) {
    throw std::invalid_argument(where_ + ": fails on a probe of zeros (images " + std::to_string(cameras_) + "x3x" +
                                std::to_string(image_size_) + "x" + std::to_string(image_size_) + "): " +
                                last_line(e.what()));
  }
  if (out.scalar_type() != torch::kFloat)
    throw std::invalid_argument(where_ + ": output of dtype " + std::string(c10::toString(out.scalar_type())) +
                                ", expected Float (float32)");
  if (out.dim() != 3 || out.size(0) != 2 || out.size(1) < 1 || out.size(2) < 1)
    throw std::invalid_argument(where_ + ": output of shape " + c10::str(out.sizes()) +
                                " on a probe of 2 rows, expected [B, T, d] = [2, T, d]");
  tokens_ = out.size(1), token_dim_ = out.size(2);
  if (native_) fast_ = std::make_shared<FastVLAEncoder>(*native_);
}

torch::Tensor VLABackbone::run(const torch::Tensor& images, const torch::Tensor& words, const torch::Tensor& state) const {
  torch::NoGradGuard g;
  if (native_) {
    const auto& enc = native_.ptr();  // the holder is const here; the module itself is not
    if (enc->parameters().front().device() != images.device()) enc->to(images.device());
    return enc->forward(images, words, state);
  }
  auto& m = jit(script_);
  const auto params = m.parameters();
  if (params.begin() != params.end() && (*params.begin()).device() != images.device()) m.to(images.device());
  return m.forward({images, words, state}).toTensor();
}

torch::Tensor VLABackbone::forward(const torch::Tensor& frames, const torch::Tensor& words,
                                   const torch::Tensor& state) const {
  const int64_t B = frames.size(0);
  if (fused() && frames.scalar_type() == torch::kUInt8 && frames.device().is_cpu() && B <= kFusedMaxRows &&
      frames.dim() == 2 && frames.size(1) == cameras_ * image_size_ * image_size_ * 3 && words.dim() == 2 &&
      words.size(0) == B && words.size(1) == max_words_ && state.dim() == 2 && state.size(0) == B &&
      state.size(1) <= state_dim_) {
    const auto f = frames.contiguous();
    const auto w = words.to(torch::kCPU, torch::kLong).contiguous();
    auto s = torch::zeros({B, state_dim_});
    s.narrow(1, 0, state.size(1)).copy_(state);
    auto out = torch::empty({B, tokens_, token_dim_});
    std::lock_guard<std::mutex> lock(*fast_mu_);
    fast_->forward(f.data_ptr<uint8_t>(), w.data_ptr<int64_t>(), s.data_ptr<float>(), B, out.data_ptr<float>());
    return out;
  }
  auto images = frames.scalar_type() == torch::kUInt8 ? frames_to_float(frames, cameras_, image_size_) : frames;
  auto s = state;
  if (s.size(1) < state_dim_) s = torch::cat({s, torch::zeros({s.size(0), state_dim_ - s.size(1)}, s.options())}, 1);
  auto out = run(images, words.to(images.device()), s);
  if (out.dim() != 3 || out.size(0) != frames.size(0) || out.size(1) != tokens_ || out.size(2) != token_dim_)
    throw std::invalid_argument(where_ + ": output of shape " + c10::str(out.sizes()) + ", expected [" +
                                std::to_string(frames.size(0)) + ", " + std::to_string(tokens_) + ", " +
                                std::to_string(token_dim_) + "]");
  if (out.scalar_type() != torch::kFloat)
    throw std::invalid_argument(where_ + ": output of dtype " + std::string(c10::toString(out.scalar_type())) +
                                ", expected Float (float32)");
  return out.detach();
}

std::vector<torch::Tensor> VLABackbone::parameters() const {
  return native_ ? native_->parameters() : std::vector<torch::Tensor>{};
}

bool VLABackbone::is_training() const {
  if (native_) {
    if (native_->is_training()) return true;
    for (const auto& c : native_->modules())
      if (c->is_training()) return true;
    return false;
  }
  return jit(script_).is_training();
}

}  // namespace otql
