// A fused, autograd-free CPU forward for small inference batches (a policy acting in one env:
// best of N = 5 candidates → 5 rows). LibTorch's path pays OpenBLAS's packing of every
// weight matrix on each call and per-op dispatch, ~0.45 ms per Euler step of a 4×512 flow at
// 5 rows (perf: 21 % in sgemm's copy routines); here the weights are packed once per
// snapshot into panels of 16 (AVX2) or 32 (AVX-512) outputs, and each layer is one pass over
// its panels with all rows of a small batch (up to 6 or 8) in registers, with a vectorized
// erf for GELU.
// Used for inference, evaluation and the no-grad sampling of training (targets, V̂ samples,
// distillation targets; agents/actor_critic.h); gradients stay on LibTorch autograd. Results
// match the LibTorch forward to float rounding (tested).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace otql {

class MLPImpl;
class VectorFieldImpl;
class CriticEnsembleImpl;

// Which compiled kernels run: picked by a CPU feature test; tests can ask for a lower one.
enum class FastIsa { generic, avx2, avx512 };
FastIsa best_fast_isa();
bool fast_isa_supported(FastIsa isa);
const char* fast_isa_name(FastIsa isa);

// One dense layer, weights [in][out] row-major (transposed from torch's Linear), then an activation and an optional LayerNorm.
struct FastLayer {
  int64_t in = 0, out = 0;
  std::vector<float> w, b;
  int activation = 0;       // 0 none, 1 gelu, 2 relu, 3 silu, 4 tanh
  bool layer_norm = false;  // over the layer's outputs
  std::vector<float> ln_w, ln_b;  // affine LayerNorm parameters (empty: none)
  std::vector<float> packed, packed_b;  // panels [out/P][in][P] and bias, zero-padded (P by ISA)
  // Or borrowed (fast_kernels::borrow_matrix): W [in][out] and bias read in place, in the
  // memory of keep_w / keep_b when they came from tensors.
  const float* bw = nullptr;
  const float* bb = nullptr;
  torch::Tensor keep_w, keep_b;
};

// Whether a fused network copies the weights it is built from (a snapshot: inference's cached
// samplers) or reads them in place where the layout allows (training's per-call passes, over
// weights that do not change during the call; the critic's [in][out] heads, not a Linear's
// [out][in]).
enum class FastWeights { copy, borrow };

class FastMLP {
 public:
  FastMLP() = default;
  static FastMLP from_mlp(MLPImpl& mlp, const std::string& activation, FastIsa isa = best_fast_isa());
  // Head k of a critic ensemble as a plain MLP (borrow: its [in][out] weights read in place).
  static FastMLP from_critic_head(CriticEnsembleImpl& critic, int64_t k, const std::string& activation,
                                  bool layer_norm, FastIsa isa = best_fast_isa(),
                                  FastWeights weights = FastWeights::copy);
  // From layers the caller filled (w [in][out] row-major, b, activation code, LayerNorm),
  // packed for `isa` (the VLA encoder's linears: otql/nn/vla_fast.h).
  static FastMLP from_layers(std::vector<FastLayer> layers, FastIsa isa = best_fast_isa());
  // y [rows, out] = MLP(x [rows, in]); `scratch` is resized as needed (no allocation once warm).
  void forward(const float* x, int64_t rows, float* y, std::vector<float>& scratch) const;
  int64_t in() const { return layers_.front().in; }
  int64_t out() const { return layers_.back().out; }

 private:
  // Packs the layers' w and b for `isa` (from_layers); throws std::invalid_argument if the CPU lacks it.
  void set_isa(FastIsa isa);
  std::vector<FastLayer> layers_;
  FastIsa isa_ = FastIsa::generic;
};

// Every head of a critic ensemble on raw floats: the fused counterpart of CriticEnsemble's
// forward for the no-grad evaluations of training (TD targets, V̂ samples). The LibTorch path
// runs them through OpenBLAS at the kernel the machine allows (Haswell here, ~110 GFLOP/s on
// one core); the packed AVX-512 tiles reach ~225 GFLOP/s on a 256-wide layer.
class FastCritic {
 public:
  FastCritic(CriticEnsembleImpl& critic, FastIsa isa = best_fast_isa(), FastWeights weights = FastWeights::copy);
  // Q_k(s, a) for every head k: s [R, ds], a [R, da] on the CPU → [K, R]. Row blocks run on
  // the intra-op threads; a row's value does not depend on its block.
  torch::Tensor forward(const torch::Tensor& s, const torch::Tensor& a);

 private:
  struct Workspace {
    std::vector<float> cin, q, scratch;
  };
  std::vector<FastMLP> heads_;
  // Per calling thread, reused by every FastCritic (most live for one call): no allocation once warm.
  static std::vector<Workspace>& pool() {
    thread_local std::vector<Workspace> p;
    return p;
  }
};

// Best-of-N Euler sampling of a flow ranked by the mean of a critic ensemble, on raw floats:
// the fused counterpart of agents/actor_critic.h's best_of_n for small batches. Noise comes
// from torch's generator as in the LibTorch path, so both give the same samples.
class FastBestOfN {
 public:
  FastBestOfN(VectorFieldImpl& field, const std::string& flow_activation, CriticEnsembleImpl& critic,
              const std::string& critic_activation, bool critic_layer_norm, int64_t nfe, bool clip,
              double clip_value, FastIsa isa = best_fast_isa(), FastWeights critic_weights = FastWeights::copy);
  // The flow alone (no ranking: sample_from with n = 1 only).
  FastBestOfN(VectorFieldImpl& field, const std::string& flow_activation, int64_t nfe, bool clip, double clip_value,
              FastIsa isa = best_fast_isa());
  // c: normalized conditions [B, do] on the CPU → chunks [B, D]. Blocks of states run on
  // the intra-op threads (one block per thread from 16 candidates per block on).
  torch::Tensor sample(const torch::Tensor& c, int64_t n);
  // The same from given noise z [B·n, D] (candidate j of state b in row b·n + j).
  torch::Tensor sample_from(const torch::Tensor& c, const torch::Tensor& z, int64_t n);

 private:
  struct Workspace {  // one per block: buffers reused across calls (no allocation once warm)
    std::vector<float> x, in, v, q, qk, cin, scratch;
  };
  // Best of n for B states: conditions cp [B, do], noise zp [B·n, D] → op [B, D].
  void run(const float* cp, const float* zp, int64_t B, int64_t n, float* op, Workspace& w) const;

  FastMLP field_;
  std::vector<FastMLP> heads_;
  std::vector<float> freqs_;
  int64_t x_dim_, cond_dim_, time_dim_, nfe_;
  bool fourier_, clip_;
  float clip_value_;
  // Per calling thread, reused by every sampler (training builds one per call): no allocation once warm.
  static std::vector<Workspace>& pool() {
    thread_local std::vector<Workspace> p;
    return p;
  }
};

}  // namespace otql
