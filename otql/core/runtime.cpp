#include "otql/core/runtime.h"

#include <torch/torch.h>

#include <algorithm>
#include <thread>
#include <utility>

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
  // A thread count far above the cores only thrashes (and 100000 would spawn without end).
  const int cores = int(std::max(1u, std::thread::hardware_concurrency()));
  const int64_t max_threads = std::max(4, 4 * cores);
  for (const auto& [key, value] : {std::pair<const char*, int64_t>{"threads", rt.threads}, {"blas_threads", rt.blas_threads}})
    if (value > max_threads)
      throw ConfigError(where + ": " + key + ": " + std::to_string(value) + " is more than 4 x this machine's " +
                        std::to_string(cores) + " cores (at most " + std::to_string(max_threads) + ")");
  tune_allocator();
  configure_threads(int(rt.threads), int(rt.blas_threads));
  torch::manual_seed(uint64_t(rt.seed));
  if (dev.is_cuda()) torch::cuda::manual_seed_all(uint64_t(rt.seed));
  return dev.str();
}

}  // namespace otql
