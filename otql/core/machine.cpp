#include "otql/core/machine.h"

#include "otql/core/build_info.h"

#include <torch/torch.h>
#include <torch/version.h>

#include <spdlog/spdlog.h>

#include <dlfcn.h>

#include <cstdlib>
#include <malloc.h>
#include <omp.h>

#include <algorithm>
#include <fstream>
#include <vector>

#include "otql/core/files.h"
#include "otql/core/process_setup.h"
#include <thread>

namespace otql {

void tune_allocator() {
  mallopt(M_MMAP_THRESHOLD, 256 << 20);
  mallopt(M_TRIM_THRESHOLD, 512 << 20);
  mallopt(M_TOP_PAD, 64 << 20);
}

int configure_threads(int requested, int blas_threads) {
  const int n = requested > 0 ? requested : usable_cores();
  at::set_num_threads(n);
  // Looked up at run time: the BLAS behind libblas.so.3 is chosen by Debian's alternatives.
  using SetThreads = void (*)(int);
  using GetParallel = int (*)();
  auto* set = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads"));
  auto* parallel = reinterpret_cast<GetParallel>(dlsym(RTLD_DEFAULT, "openblas_get_parallel"));
  if (set) {
    // Auto (0): an OpenMP OpenBLAS (openblas_get_parallel() == 2) runs on LibTorch's own
    // OpenMP threads, so it gets all n; a pthread OpenBLAS has a second pool of spinning
    // threads, which on 2 cores next to LibTorch's measured 2.4x slower, so it gets 1.
    const bool shares_pool = parallel && parallel() == 2;
    set(blas_threads > 0 ? blas_threads : (shares_pool ? n : 1));
  }
  return n;
}

// omp_set_num_threads, not at::set_num_threads: LibTorch's also rebuilds its pthreadpool
// (new threads) on every call. LibTorch's OpenMP backend reads omp_get_max_threads() for
// each parallel op, and an OpenMP OpenBLAS adopts the same count on its next call.
SerialThreads::SerialThreads() {
  const int n = omp_get_max_threads();
  if (n > 1 && !omp_in_parallel()) {
    saved_ = n;
    omp_set_num_threads(1);
  }
}

SerialThreads::~SerialThreads() {
  if (saved_ > 0) omp_set_num_threads(saved_);
}

namespace {
std::string cpu_model() {
  std::ifstream in("/proc/cpuinfo");
  for (std::string line; std::getline(in, line);)
    if (line.rfind("model name", 0) == 0) return line.substr(line.find(':') + 2);
  return "unknown";
}

// The BLAS actually mapped into this process (Debian switches it through alternatives, one
// per soname: libblas.so.3 and libopenblas.so.0 can point at different OpenBLAS builds, and
// then both are listed).
std::string blas_in_use() {
  // Make sure the BLAS is loaded: LibTorch resolves it lazily on the first GEMM.
  (void)torch::mm(torch::ones({2, 2}), torch::ones({2, 2}));
  std::ifstream maps("/proc/self/maps");
  std::vector<std::string> openblas;
  std::string other = "unknown";
  for (std::string line; std::getline(maps, line);) {
    const auto slash = line.find('/');
    if (slash == std::string::npos) continue;
    const std::string path = line.substr(slash);
    if (path.find("openblas") != std::string::npos) {
      // One entry per build folder (its libblas.so.3, liblapack.so.3 and libopenblas files).
      const std::string dir = path.substr(0, path.rfind('/') + 1);
      auto same = std::find_if(openblas.begin(), openblas.end(), [&](const std::string& p) { return p.rfind(dir, 0) == 0; });
      if (same == openblas.end())
        openblas.push_back(path);
      else if (path.find("libopenblas") != std::string::npos)
        *same = path;  // name the library itself rather than its BLAS/LAPACK front
    } else if (path.find("mkl") != std::string::npos) {
      other = "MKL (" + path + ")";
    } else if (path.find("libblas") != std::string::npos && other == "unknown") {
      other = "reference BLAS (" + path + ")";
    }
  }
  if (openblas.empty()) return other;
  std::string s = openblas.size() > 1 ? "OpenBLAS, MIXED builds (" : "OpenBLAS (";
  for (size_t i = 0; i < openblas.size(); ++i) s += (i ? ", " : "") + openblas[i];
  return s + ")";
}

// "OpenMP, 2 threads" from OpenBLAS itself; empty for another BLAS.
std::string blas_threading() {
  using GetInt = int (*)();
  auto* parallel = reinterpret_cast<GetInt>(dlsym(RTLD_DEFAULT, "openblas_get_parallel"));
  auto* threads = reinterpret_cast<GetInt>(dlsym(RTLD_DEFAULT, "openblas_get_num_threads"));
  if (!parallel || !threads) return "";
  const int mode = parallel();
  const char* kind = mode == 2 ? "OpenMP" : mode == 1 ? "pthreads" : "sequential";
  return std::string(kind) + ", " + std::to_string(threads()) + " thread" + (threads() == 1 ? "" : "s");
}

// The kernel OpenBLAS picked (openblas_get_corename: "Haswell", "SkylakeX", or "Prescott",
// its SSE3 fallback on CPUs it does not know), and OPENBLAS_CORETYPE when the environment sets
// it (the user's or the machine's choice, never changed here).
std::string blas_kernel() {
  using GetName = char* (*)();
  auto* corename = reinterpret_cast<GetName>(dlsym(RTLD_DEFAULT, "openblas_get_corename"));
  if (!corename) return "";
  std::string s = std::string("kernel ") + corename();
  if (std::getenv("OTQL_BLAS_FORCED")) return s + blas_force_description();
  if (const char* forced = std::getenv("OPENBLAS_CORETYPE")) s += std::string(", OPENBLAS_CORETYPE=") + forced;
  if (const char* l2 = std::getenv("OPENBLAS_L2_SIZE")) s += std::string(", OPENBLAS_L2_SIZE=") + l2;
  return s + blas_force_description();
}

std::string blas_description() {
  const auto threading = blas_threading(), kernel = blas_kernel();
  std::string extra = kernel;
  if (!threading.empty()) extra += (extra.empty() ? "" : ", ") + threading;
  return blas_in_use() + (extra.empty() ? "" : " [" + extra + "]");
}
}  // namespace

Json machine_info() {
  Json j = Json::object();
  j.set("cpu", cpu_model());
  j.set("cores", static_cast<int>(std::thread::hardware_concurrency()));
  j.set("usable_cores", usable_cores());
  j.set("openmp_wait", openmp_wait_description());
  j.set("threads", at::get_num_threads());
  j.set("blas", blas_description());
  j.set("libtorch", std::string(TORCH_VERSION));
  j.set("otql", build_revision());
  j.set("cuda_available", torch::cuda::is_available());
  return j;
}

std::string machine_line() {
  const int cores = int(std::thread::hardware_concurrency()), usable = usable_cores();
  return cpu_model() + ", " + std::to_string(cores) + " cores" +
         (usable != cores ? " (" + std::to_string(usable) + " usable)" : "") + ", " + std::to_string(at::get_num_threads()) +
         " threads (" + openmp_wait_description() + "), " + blas_description() + ", LibTorch " + TORCH_VERSION +
         ", otql " + build_revision();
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
