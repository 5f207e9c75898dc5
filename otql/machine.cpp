#include "otql/machine.h"

#include <torch/torch.h>
#include <torch/version.h>

#include <fstream>
#include <thread>

namespace otql {

int configure_threads(int requested) {
  const int n = requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(n);
  return n;
}

namespace {
std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

// The BLAS actually mapped into this process (Debian switches it through alternatives).
std::string blas_in_use() {
  // Make sure the BLAS is loaded: LibTorch resolves it lazily on the first GEMM.
  (void)torch::mm(torch::ones({2, 2}), torch::ones({2, 2}));
  std::ifstream maps("/proc/self/maps");
  std::string found = "unknown";
  for (std::string line; std::getline(maps, line);) {
    const auto slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    if (path.find("openblas") != std::string::npos) return "OpenBLAS (" + path + ")";
    if (path.find("mkl") != std::string::npos) return "MKL (" + path + ")";
    if (path.find("libblas") != std::string::npos) found = "reference BLAS (" + path + ")";
  }
  return found;
}
}  // namespace

Json machine_info() {
  Json j = Json::object();
  j.set("cpu", cpu_model());
  j.set("cores", static_cast<int>(std::thread::hardware_concurrency()));
  j.set("threads", at::get_num_threads());
  j.set("blas", blas_in_use());
  j.set("libtorch", std::string(TORCH_VERSION));
  j.set("cuda_available", torch::cuda::is_available());
  return j;
}

std::string machine_line() {
  return cpu_model() + ", " + std::to_string(std::thread::hardware_concurrency()) + " cores, " +
         std::to_string(at::get_num_threads()) + " threads, " + blas_in_use() + ", LibTorch " + TORCH_VERSION;
}

}  // namespace otql
