// Hostile inputs at the core: FIFOs where files are expected, absurd thread counts, and two
// processes on one run directory (issue 13). Each case fails (or hangs) without its fix.
#include <catch2/catch.hpp>

#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <filesystem>
#include <memory>
#include <fstream>

#include "otql/core/config.h"
#include "otql/core/files.h"
#include "otql/core/run_dir.h"
#include "otql/core/runtime.h"
#include "otql/data/dataset.h"

using namespace otql;
namespace fs = std::filesystem;

namespace {
std::string scratch(const std::string& name) {
  const auto dir = fs::temp_directory_path() / "otql_hostile_test";
  fs::create_directories(dir);
  const auto p = (dir / name).string();
  fs::remove_all(p);
  return p;
}
struct Tiny {
  int64_t steps = 1;
  template <class V>
  void visit(V& v) {
    v("steps", steps);
  }
};
}  // namespace

TEST_CASE("FIFOs and directories are refused where a file is expected (no blocking open)", "[hostile]") {
  const auto fifo = scratch("pipe");
  REQUIRE(::mkfifo(fifo.c_str(), 0600) == 0);
  // Each of these would block forever in open() on the FIFO without the check.
  CHECK_THROWS_WITH(load_config<Tiny>(fifo, {}), Catch::Contains(fifo) && Catch::Contains("not a regular file"));
  CHECK_THROWS_WITH(read_dataset(fifo), Catch::Contains(fifo) && Catch::Contains("not a regular file"));
  CHECK_THROWS_WITH(read_file(fifo), Catch::Contains("not a regular file"));
  CHECK_THROWS_WITH(require_regular_file(fifo, "checkpoint"), Catch::Contains("checkpoint: " + fifo));
  CHECK_THROWS_WITH(require_regular_file(fs::temp_directory_path().string(), "x"), Catch::Contains("not a regular file"));
  // A config whose `base:` names the FIFO.
  const auto cfg = scratch("with_base.yaml");
  std::ofstream(cfg) << "base: " << fifo << "\nsteps: 2\n";
  CHECK_THROWS_WITH(load_config<Tiny>(cfg, {}), Catch::Contains("not a regular file"));
  fs::remove(fifo);
}

TEST_CASE("thread counts far above the cores are a config error", "[hostile]") {
  RuntimeConfig rt;
  rt.threads = 100000;
  CHECK_THROWS_AS(apply_runtime(rt, "x.yaml"), ConfigError);
  CHECK_THROWS_WITH(apply_runtime(rt, "x.yaml"), Catch::Contains("x.yaml: threads: 100000 is more than"));
  rt.threads = 1;
  rt.blas_threads = 5000;
  CHECK_THROWS_WITH(apply_runtime(rt, "x.yaml"), Catch::Contains("blas_threads: 5000"));
  rt.blas_threads = 0;
  CHECK_NOTHROW(apply_runtime(rt, "x.yaml"));
}

TEST_CASE("runs started in the same second get distinct default directories", "[hostile]") {
  // Two `otql collect` started together by a script once chose the same runs/<name>-<time>, and
  // the second stopped on the first one's lock.
  const auto dir = scratch("default_names");
  fs::create_directories(dir);
  const auto cwd = fs::current_path();
  fs::current_path(dir);
  std::vector<std::string> paths;
  {
    std::vector<std::unique_ptr<RunDir>> runs;
    for (int k = 0; k < 3; ++k) {
      runs.push_back(std::make_unique<RunDir>(RunDirOptions{"", "same", false, false}, "k: 1\n"));
      paths.push_back(runs.back()->path());
    }
  }
  fs::current_path(cwd);
  std::sort(paths.begin(), paths.end());
  CHECK(std::unique(paths.begin(), paths.end()) == paths.end());
  for (const auto& p : paths) CHECK(fs::exists(dir + "/" + p + "/config.yaml"));
}

TEST_CASE("a run directory is locked for its run: a second run on it is refused naming the PID", "[hostile]") {
  const auto dir = scratch("locked_run");
  {
    RunDir first({dir, "test", false, false}, "steps: 1\n");
    std::ofstream(first.file("eval.csv")) << "step\n1\n";
    // A resume or an --overwrite of the same directory while `first` lives.
    CHECK_THROWS_WITH(RunDir({dir, "test", false, true}, ""),
                      Catch::Contains("in use by another otql process (pid " + std::to_string(::getpid()) + ")"));
    CHECK_THROWS_WITH(RunDir({dir, "test", true, false}, "steps: 2\n"), Catch::Contains("in use"));
    // The refused --overwrite removed nothing.
    CHECK(fs::exists(first.file("eval.csv")));
    CHECK(read_file(first.file("config.yaml")) == "steps: 1\n");
  }
  // Released with the run: a resume now works.
  CHECK_NOTHROW(RunDir({dir, "test", false, true}, ""));
}
