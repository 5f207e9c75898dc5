// The vision-language backbone of the VLA protocol (issue 16): camera frames + a language
// instruction + the robot state → prefix tokens [B, T, d] for the SmolVLA-style action head
// (otql/nn/action_head.h), as SmolVLA's VLM gives its action expert:
//   image tokens    per camera, a patch encoder (conv k = stride = patch) → (S/patch)² tokens,
//                   plus a learned position and camera embedding
//   language tokens a word-level embedding of the instruction: lower-cased words of letters
//                   and digits, ids from a fixed vocabulary (the pretraining instructions);
//                   an unknown word → the one UNK id (1), padding → PAD (0, masked in attention)
//   state token     one linear embedding of the normalized state (zero-padded to state_dim)
// then `layers` transformer encoder layers and a final LayerNorm. T = cameras·(S/patch)² +
// max_words + 1.
//
// `otql pretrain` trains it (VLAEncoder); every later stage loads it frozen from its file
// through VLABackbone, which also accepts a TorchScript file (an exported external encoder)
// with the same inputs and these attributes: image_size, cameras, state_dim, max_words (int)
// and vocab (List[str], may be empty: every word UNK). Both share one set of errors, each
// naming the config key and the file (std::invalid_argument).
#pragma once

#include <torch/torch.h>

#include <cstdint>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace otql {

class FastVLAEncoder;

// Word-level tokenizer over a fixed vocabulary.
class Vocabulary {
 public:
  static constexpr int64_t kPad = 0, kUnk = 1;
  Vocabulary() = default;
  explicit Vocabulary(std::vector<std::string> words);  // ids 2, 3, … in this order
  // The sorted distinct words of `sentences`.
  static Vocabulary from_sentences(const std::vector<std::string>& sentences);
  static std::vector<std::string> split(const std::string& sentence);  // lower-cased [a-z0-9]+ runs
  // Ids of the first max_len words, PAD after them.
  std::vector<int64_t> encode(const std::string& sentence, int64_t max_len) const;
  int64_t size() const { return int64_t(words_.size()) + 2; }
  const std::vector<std::string>& words() const { return words_; }

 private:
  std::vector<std::string> words_;
};

struct VLAEncoderConfig {
  int64_t image_size = 32;
  int64_t cameras = 1;
  int64_t patch = 8;
  int64_t d_model = 64;
  int64_t heads = 4;
  int64_t layers = 2;
  int64_t max_words = 16;
  int64_t state_dim = 32;
  template <class V>
  void visit(V& v);
  int64_t tokens() const { return cameras * (image_size / patch) * (image_size / patch) + max_words + 1; }
};

// uint8 frames [B, cameras·S·S·3] (cameras one after the other, S×S×3 row-major) →
// float [B, cameras, 3, S, S] in [−0.5, 0.5].
torch::Tensor frames_to_float(const torch::Tensor& frames, int64_t cameras, int64_t image_size);
// DrQ's random shift: replicate-pad each image by `pad` and crop S×S at a random offset (per
// image, torch's generator). Shapes unchanged; pad = 0 returns the input.
torch::Tensor random_shift(const torch::Tensor& images, int64_t pad);

// The in-project encoder (trainable; frozen once loaded through VLABackbone).
class VLAEncoderImpl : public torch::nn::Module {
 public:
  VLAEncoderImpl(const VLAEncoderConfig& cfg, int64_t vocab_size);
  // images float [B, cameras, 3, S, S]; words int64 [B, max_words]; state [B, state_dim] → [B, T, d].
  torch::Tensor forward(const torch::Tensor& images, const torch::Tensor& words, const torch::Tensor& state);
  const VLAEncoderConfig& config() const { return cfg_; }

 private:
  VLAEncoderConfig cfg_;
  torch::nn::Conv2d patch_{nullptr};
  torch::nn::Embedding word_{nullptr};
  torch::nn::Linear state_{nullptr};
  torch::Tensor image_pos_, camera_, word_pos_;
  std::vector<torch::nn::TransformerEncoderLayer> layers_;
  torch::nn::LayerNorm norm_{nullptr};
};
TORCH_MODULE(VLAEncoder);

// Writes the encoder, its config and vocabulary as one backbone file (atomic).
void save_vla_backbone(const std::string& path, VLAEncoder& encoder, const Vocabulary& vocab);
// FNV-1a (64 bit) of a file's bytes, as the checkpoints record the backbone they were trained on.
int64_t file_checksum(const std::string& path);

// What the run expects of a backbone.
struct VLAExpect {
  int64_t image_size = 0, cameras = 0, state_dim = 0;  // state_dim: the task's, ≤ the backbone's
};

// A frozen backbone from a file: eval mode, no gradient, its parameters outside every
// optimizer and checkpoint (the file is the backbone; checkpoints hold its checksum).
class VLABackbone {
 public:
  // Throws std::invalid_argument "<key>: <path>: …" for a missing or unreadable file, a file
  // that is neither a backbone of `otql pretrain` nor a TorchScript module, a missing
  // attribute, an image size, camera count or state size that does not fit `expect`, and an
  // output (on a probe of zeros) of the wrong shape or dtype.
  VLABackbone(const std::string& path, const VLAExpect& expect, const std::string& key = "vla.backbone");
  // frames uint8 [B, image_bytes] (or float [B, cameras, 3, S, S] already converted and
  // shifted); words [B, max_words]; state [B, ≤ state_dim] normalized → [B, T, d], no gradient.
  torch::Tensor forward(const torch::Tensor& frames, const torch::Tensor& words, const torch::Tensor& state) const;
  int64_t tokens() const { return tokens_; }
  int64_t token_dim() const { return token_dim_; }
  int64_t image_size() const { return image_size_; }
  int64_t cameras() const { return cameras_; }
  int64_t state_dim() const { return state_dim_; }
  int64_t max_words() const { return max_words_; }
  const Vocabulary& vocab() const { return vocab_; }
  const std::string& path() const { return path_; }
  int64_t checksum() const { return checksum_; }
  bool scripted() const { return script_ != nullptr; }
  // The encoder's parameters (native files; empty for TorchScript), for the frozen tests.
  std::vector<torch::Tensor> parameters() const;
  bool is_training() const;  // whether any part is in training mode (never, after loading)
  // Native files: uint8 frames of at most kFusedMaxRows rows on the CPU (acting, serving) run
  // through the fused forward of otql/nn/vla_fast.h, which gives LibTorch's numbers to float
  // rounding; set_fused(false) makes every call take LibTorch's path (tests, benchmarks).
  static constexpr int64_t kFusedMaxRows = 16;
  void set_fused(bool on) const { fused_ = on; }
  bool fused() const { return fused_ && fast_ != nullptr; }

 private:
  torch::Tensor run(const torch::Tensor& images, const torch::Tensor& words, const torch::Tensor& state) const;
  std::string path_, where_;
  VLAEncoder native_{nullptr};
  std::shared_ptr<void> script_;  // torch::jit::Module (jit headers stay out of this header)
  Vocabulary vocab_;
  int64_t image_size_ = 0, cameras_ = 0, state_dim_ = 0, max_words_ = 0, tokens_ = 0, token_dim_ = 0;
  int64_t checksum_ = 0;
  std::shared_ptr<FastVLAEncoder> fast_;
  std::shared_ptr<std::mutex> fast_mu_ = std::make_shared<std::mutex>();  // its buffers serve one call at a time
  mutable bool fused_ = true;
};

template <class V>
void VLAEncoderConfig::visit(V& v) {
  v("image_size", image_size);
  v("cameras", cameras);
  v("patch", patch);
  v("d_model", d_model);
  v("heads", heads);
  v("layers", layers);
  v("max_words", max_words);
  v("state_dim", state_dim);
}

}  // namespace otql
