// A run directory: resolved config.yaml, log.txt (spdlog, mirrored to the console),
// metrics.csv (step, wall time, named scalars) and summary.json at the end.
#pragma once

#include <chrono>
#include <fstream>
#include <map>
#include <string>
#include <vector>

#include "otql/core/json.h"

namespace otql {

struct RunDirOptions {
  std::string out;         // directory; empty: runs/<name>-<timestamp>
  std::string name = "run";
  bool overwrite = false;  // an existing non-empty directory is refused unless set
  bool resume = false;     // continue a run in `out`: keep config.yaml, append to the logs
};

class RunDir {
 public:
  // Creates the directory and installs the default logger (console + log.txt).
  RunDir(const RunDirOptions& opt, const std::string& resolved_config_yaml);
  ~RunDir();

  const std::string& path() const { return path_; }
  std::string file(const std::string& name) const { return path_ + "/" + name; }
  double elapsed_s() const;  // including the time of the segments before a resume
  void set_elapsed_offset(double s) { offset_s_ = s; }
  // A resumed run rewrites its CSV logs without the rows written after its checkpoint
  // (step > `step`), so that the logs read as one uninterrupted run.
  void truncate_csv_after(const std::string& name, int64_t step) const;

  // Appends one row to metrics.csv; the first call fixes the columns (later rows must match).
  void log_metrics(int64_t step, const std::vector<std::pair<std::string, double>>& scalars);
  void write_summary(const Json& summary) const;  // atomic

 private:
  void lock();
  int lock_fd_ = -1;
  std::string path_;
  std::ofstream metrics_;
  std::vector<std::string> columns_;
  bool columns_from_file_ = false;  // a resumed run's header: rows are matched to it by name
  bool warned_columns_ = false;
  std::chrono::steady_clock::time_point start_;
  double offset_s_ = 0;
};

// A console progress line for long loops: rate and ETA, at most every `interval_s` seconds.
class Progress {
 public:
  Progress(std::string label, int64_t total, double interval_s = 5.0);
  void update(int64_t done, const std::string& extra = "");
  double elapsed_s() const;

 private:
  std::string label_;
  int64_t total_;
  double interval_s_;
  std::chrono::steady_clock::time_point start_, last_;
};

}  // namespace otql
