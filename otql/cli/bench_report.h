// What every `otql bench …` subcommand shares: the config → runtime → run directory start,
// the machine line in the log, repeated timing, and the end (the table on stdout, the --json
// report, summary.json). A benchmark only says what it measures.
#pragma once

#include <torch/torch.h>

#include <chrono>
#include <functional>
#include <memory>
#include <sstream>
#include <string>
#include <vector>

#include "otql/cli/common.h"
#include "otql/core/config.h"
#include "otql/core/json.h"
#include "otql/core/run_dir.h"
#include "otql/core/runtime.h"

namespace otql::cli {

using BenchClock = std::chrono::steady_clock;
inline double seconds_since(BenchClock::time_point t0) {
  return std::chrono::duration<double>(BenchClock::now() - t0).count();
}

// The q-quantile of `v` (q = 0.5: the median), by nearest rank.
double quantile(std::vector<double> v, double q);

// Wall times (ms) of `f`, called once untimed per warm-up, then until at least `min_repeats`
// calls and `seconds` have passed, at most `max_repeats`. `f` must finish its own work
// (synchronize a GPU) before it returns.
std::vector<double> time_ms(const std::function<void()>& f, int64_t warmup, int64_t min_repeats,
                            int64_t max_repeats, double seconds);

// One benchmark run: its run directory (created at construction, after the config was read
// and the runtime applied), the rows, and the human-readable table.
class BenchReport {
 public:
  BenchReport(const RunArgs& args, const std::string& kind, const std::string& config_dump);
  RunDir& dir() { return *run_dir_; }
  std::ostringstream& table() { return table_; }
  void add(const Json& row) { rows_.push(row); }
  // Prints the table, writes the --json report (machine, settings, rows) and summary.json.
  int finish(const Json& settings = Json());

 private:
  std::string json_;
  std::unique_ptr<RunDir> run_dir_;
  Json rows_ = Json::array();
  std::ostringstream table_;
};

// A benchmark's config, its device, and its report, started in that order; `check` sees the
// config before anything is created (e.g. an unknown task is refused before the run directory).
template <class Config>
struct Bench {
  Config cfg;
  torch::Device device;
  BenchReport report;
  Bench(const RunArgs& args, const std::string& kind, const std::vector<std::string>& overrides,
        const std::function<void(const Config&)>& check = {})
      : cfg(checked(load_config<Config>(args.config, overrides), check)),
        device(apply_runtime(cfg.runtime, args.config)),
        report(args, kind, dump_config(cfg)) {}

 private:
  static Config checked(Config c, const std::function<void(const Config&)>& check) {
    if (check) check(c);
    return c;
  }
};

}  // namespace otql::cli
