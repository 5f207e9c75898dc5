// MLP blocks shared by flows and critics: Linear → activation (→ LayerNorm), Glorot-uniform init.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

namespace otql {

struct MLPOptions {
  int64_t in = 0, out = 0;
  std::vector<int64_t> hidden;
  std::string activation = "gelu";  // gelu | relu | silu | tanh | mish
  bool layer_norm = false;
};

class MLPImpl : public torch::nn::Module {
 public:
  explicit MLPImpl(const MLPOptions& opt);
  torch::Tensor forward(const torch::Tensor& x);
  // Linear, activation (, LayerNorm) per hidden layer, then the output Linear (otql export reads them).
  const torch::nn::Sequential& layers() const { return net_; }

 private:
  torch::nn::Sequential net_{nullptr};
};
TORCH_MODULE(MLP);

// Multiply-accumulates of one forward pass for one row (Σ over layers of in·out).
int64_t mlp_macs(const MLPOptions& opt);

torch::nn::AnyModule make_activation(const std::string& name);  // throws on an unknown name
torch::Tensor apply_activation(const std::string& name, const torch::Tensor& x);  // functional form

}  // namespace otql
