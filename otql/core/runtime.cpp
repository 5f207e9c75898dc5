#include "otql/core/runtime.h"

#include <torch/torch.h>

#include "otql/core/machine.h"

namespace otql {

std::string apply_runtime(const RuntimeConfig& rt, const std::string& config_file) {
  const std::string where = config_file.empty() ? "config" : config_file;
  torch::Device dev(torch::kCPU);
  try {
    dev = torch::Device(rt.device);
  } catch (const std::exception&) {
    throw ConfigError(where + ": device: '" + rt.device + "' is not a device (cpu, cuda, cuda:N)");
  }
  if (dev.is_cuda() && !torch::cuda::is_available())
    throw ConfigError(where + ": device: '" + rt.device + "' requested but this LibTorch build sees no CUDA device");
  tune_allocator();
  configure_threads(int(rt.threads), int(rt.blas_threads));
  torch::manual_seed(uint64_t(rt.seed));
  if (dev.is_cuda()) torch::cuda::manual_seed_all(uint64_t(rt.seed));
  return dev.str();
}

}  // namespace otql
