// The process-wide settings: the OpenBLAS kernel decision, the GEMM self-check that guards a
// forced kernel, and the usable core count.
#include <catch2/catch.hpp>

#include <sched.h>

#include <regex>
#include <thread>

#include "otql/core/build_info.h"
#include "otql/core/machine.h"
#include "otql/core/process_setup.h"

using namespace otql;

TEST_CASE("a generic OpenBLAS kernel on an AVX-512 or AVX2 CPU is replaced, a user's choice never", "[machine]") {
  CpuFlags skx{true, true}, hsw{true, false}, old{false, false};
  BlasEnv none;
  CHECK(blas_kernel_to_force("Prescott", skx, none) == "SkylakeX");
  CHECK(blas_kernel_to_force("prescott", hsw, none) == "Haswell");
  CHECK(blas_kernel_to_force("Nehalem", skx, none) == "SkylakeX");
  CHECK(blas_kernel_to_force("Sandybridge", hsw, none) == "Haswell");  // AVX kernels on an FMA CPU
  CHECK(blas_kernel_to_force("Sandybridge", old, none).empty());       // ... or the right pick
  CHECK(blas_kernel_to_force("Prescott", old, none).empty());          // nothing faster to run
  CHECK(blas_kernel_to_force("Haswell", skx, none).empty());           // a real pick is kept
  CHECK(blas_kernel_to_force("Zen", skx, none).empty());
  CHECK(blas_kernel_to_force("SkylakeX", skx, none).empty());
  CHECK(blas_kernel_to_force("", skx, none).empty());  // not OpenBLAS
  BlasEnv user;
  user.coretype_set = true;
  CHECK(blas_kernel_to_force("Prescott", skx, user).empty());
  BlasEnv l2;
  l2.l2_size_set = true;
  CHECK(blas_kernel_to_force("Prescott", skx, l2).empty());
  BlasEnv off;
  off.force_disabled = true;
  CHECK(blas_kernel_to_force("Prescott", skx, off).empty());
}

TEST_CASE("the BLAS in this process passes the GEMM self-check", "[machine]") {
  std::string detail;
  CHECK(blas_self_check(&detail));
  CHECK(detail.empty());
}

TEST_CASE("usable cores follow the affinity mask", "[machine]") {
  const int all = usable_cores();
  CHECK(all >= 1);
  CHECK(all <= int(std::max(1u, std::thread::hardware_concurrency())));
  cpu_set_t saved, one;
  REQUIRE(sched_getaffinity(0, sizeof saved, &saved) == 0);
  CPU_ZERO(&one);
  for (int c = 0; c < CPU_SETSIZE; ++c)
    if (CPU_ISSET(c, &saved)) {
      CPU_SET(c, &one);
      break;
    }
  REQUIRE(sched_setaffinity(0, sizeof one, &one) == 0);
  const int pinned = usable_cores();
  sched_setaffinity(0, sizeof saved, &saved);
  CHECK(pinned == 1);
}

TEST_CASE("every machine line and report names the source revision the binary was built from", "[machine]") {
  const std::string rev = build_revision();
  INFO("build_revision() = " << rev);
  CHECK((std::regex_match(rev, std::regex("[0-9a-f]{12}(\\+dirty)?")) || rev == "unknown"));
  const std::string line = machine_line();
  CHECK(line.size() > rev.size());
  CHECK(line.substr(line.size() - rev.size() - 7) == ", otql " + rev);
  const auto info = machine_info();
  REQUIRE(info.get("otql") != nullptr);
  CHECK(info.get("otql")->string() == rev);
}
