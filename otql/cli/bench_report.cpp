#include "otql/cli/bench_report.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <iostream>

#include "otql/core/machine.h"

namespace otql::cli {

double quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v[std::min(v.size() - 1, size_t(q * double(v.size())))];
}

std::vector<double> time_ms(const std::function<void()>& f, int64_t warmup, int64_t min_repeats,
                            int64_t max_repeats, double seconds) {
  for (int64_t k = 0; k < warmup; ++k) f();
  std::vector<double> ms;
  const auto start = BenchClock::now();
  while (int64_t(ms.size()) < max_repeats && (int64_t(ms.size()) < min_repeats || seconds_since(start) < seconds)) {
    const auto t0 = BenchClock::now();
    f();
    ms.push_back(1e3 * seconds_since(t0));
  }
  return ms;
}

BenchReport::BenchReport(const RunArgs& args, const std::string& kind, const std::string& config_dump)
    : json_(args.json), run_dir_(std::make_unique<RunDir>(RunDirOptions{args.out, kind, args.overwrite}, config_dump)) {
  spdlog::info("machine: {}", machine_line());
}

int BenchReport::finish(const Json& settings) {
  std::cout << table_.str();
  write_report_json(json_, rows_, settings);
  Json summary = Json::object();
  summary.set("machine", machine_info());
  summary.set("rows", rows_);
  run_dir_->write_summary(summary);
  return 0;
}

}  // namespace otql::cli
