#include "otql/machine.h"

#include <torch/torch.h>
#include <torch/version.h>

#include <spdlog/spdlog.h>

#include <dlfcn.h>
#include <malloc.h>

#include <fstream>

#include "otql/files.h"
#include <thread>

namespace otql {

void tune_allocator() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_TOP_PAD, 64 << 20);
}

int configure_threads(int requested, int blas_threads) {
  const int n = requested > 0 ? requested : static_cast<int>(std::max(1u, std::thread::hardware_concurrency()));
  at::set_num_threads(n);
  // Looked up at run time: the BLAS behind libblas.so.3 is chosen by Debian's alternatives.
  using SetThreads = void (*)(int);
  if (auto* f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
    f(blas_threads > 0 ? blas_threads : n);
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

void write_report_json(const std::string& path, const Json& rows, const Json& settings) {
  if (path.empty()) return;
  Json j = Json::object();
  j.set("machine", machine_info());
  if (settings.kind() == Json::Kind::Object) j.set("settings", settings);
  j.set("rows", rows);
  write_file_atomic(path, j.dump() + "\n");
  spdlog::info("wrote {}", path);
}

}  // namespace otql
