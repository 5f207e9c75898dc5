#include "otql/core/run_dir.h"

#include "otql/core/errors.h"

#include <spdlog/sinks/basic_file_sink.h>
#include <spdlog/sinks/stdout_color_sinks.h>
#include <spdlog/spdlog.h>

#include <fcntl.h>
#include <sys/file.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <limits>
#include <cstring>
#include <ctime>
#include <sstream>
#include <filesystem>
#include <stdexcept>

#include "otql/core/files.h"

namespace fs = std::filesystem;

namespace otql {

namespace {
std::string timestamp() {
  std::time_t t = std::time(nullptr);
  char buf[32];
  std::strftime(buf, sizeof buf, "%Y%m%d-%H%M%S", std::localtime(&t));
  return buf;
}

// runs/<name>-<timestamp>, or -2, -3, … when another process took that name in the same second
// (two collects started together by a script did): mkdir is atomic, so the first to create a
// name owns it.
std::string claim_default_path(const std::string& name) {
  const std::string base = "runs/" + name + "-" + timestamp();
  std::error_code ec;
  fs::create_directories("runs", ec);
  for (int k = 1; k <= 1000; ++k) {
    const std::string path = k == 1 ? base : base + "-" + std::to_string(k);
    if (fs::create_directory(path, ec)) return path;
    if (ec) break;  // not "exists": let the caller report the real error on `base`
  }
  return base;
}
}  // namespace

RunDir::RunDir(const RunDirOptions& opt, const std::string& resolved_config_yaml)
    : start_(std::chrono::steady_clock::now()) {
  path_ = opt.out.empty() ? claim_default_path(opt.name) : opt.out;
  if (opt.resume) {
    if (!fs::exists(file("config.yaml")))
      throw std::invalid_argument(path_ + ": nothing to resume (no config.yaml; was the run started?)");
  }
  const bool clean = !opt.resume && fs::exists(path_) && !fs::is_empty(path_);
  if (clean && !opt.overwrite)
    throw std::invalid_argument(path_ + ": run directory exists and is not empty (use --overwrite)");
  std::error_code ec;
  fs::create_directories(path_, ec);
  if (ec || !fs::is_directory(path_))
    throw IoError(path_ + ": cannot create the run directory (" + (ec ? ec.message() : "not a directory") +
                  "); choose another --out");
  lock();  // before anything in the directory changes: another run may be writing it
  if (clean) {
    for (const char* f : {"config.yaml", "log.txt", "metrics.csv", "eval.csv", "summary.json"}) fs::remove(path_ + "/" + f);
    fs::remove_all(path_ + "/checkpoints");  // a stale checkpoints/last must not be resumed
  }
  if (!opt.resume) write_file_atomic(file("config.yaml"), resolved_config_yaml);

  auto console = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  // A resumed run appends to log.txt, so every attempt's lines (a killed one's last words
  // included) are kept; the attempt number counts the run directory's earlier openings.
  int attempt = 1;
  if (opt.resume) {
    std::ifstream old(file("log.txt"));
    for (std::string line; std::getline(old, line);)
      if (line.find("] new run directory: ") != std::string::npos || line.find("] resuming run directory: ") != std::string::npos)
        ++attempt;
  }
  auto logfile = std::make_shared<spdlog::sinks::basic_file_sink_mt>(file("log.txt"), !opt.resume);
  auto logger = std::make_shared<spdlog::logger>("otql", spdlog::sinks_init_list{console, logfile});
  logger->set_pattern("[%H:%M:%S.%e] [%^%l%$] %v");
  logger->flush_on(spdlog::level::info);
  spdlog::set_default_logger(logger);
  if (opt.resume) spdlog::info("resuming run directory: {} (attempt {})", path_, attempt);
  else spdlog::info("new run directory: {}", path_);
}

void RunDir::truncate_csv_after(const std::string& name, int64_t step) const {
  std::ifstream in(file(name));
  if (!in) return;
  std::string line, kept;
  for (bool header = true; std::getline(in, line); header = false)
    if (header || (!line.empty() && std::stoll(line.substr(0, line.find(','))) <= step)) kept += line + "\n";
  in.close();
  write_file_atomic(file(name), kept);
}

// An advisory lock (flock) on <dir>/.otql.lock, held for the run's lifetime and released by the
// kernel when the process ends (SIGKILL included), so that two runs (a second --resume, an
// --overwrite) never interleave their files. The file holds the owner's PID for the message.
void RunDir::lock() {
  const std::string f = file(".otql.lock");
  lock_fd_ = ::open(f.c_str(), O_RDWR | O_CREAT | O_CLOEXEC, 0644);
  if (lock_fd_ < 0) throw std::runtime_error(f + ": cannot create the run lock: " + std::strerror(errno));
  if (::flock(lock_fd_, LOCK_EX | LOCK_NB) != 0) {
    char buf[32] = {0};
    const ssize_t n = ::pread(lock_fd_, buf, sizeof buf - 1, 0);
    ::close(lock_fd_);
    lock_fd_ = -1;
    const std::string pid = n > 0 ? std::string(buf, size_t(n)) : std::string("?");
    throw std::invalid_argument(path_ + ": in use by another otql process (pid " + pid.substr(0, pid.find('\n')) +
                                "); wait for it to end or choose another --out");
  }
  const std::string pid = std::to_string(::getpid()) + "\n";
  if (::ftruncate(lock_fd_, 0) != 0 || ::pwrite(lock_fd_, pid.data(), pid.size(), 0) != ssize_t(pid.size()))
    spdlog::warn("{}: cannot write the PID into the run lock", f);
}

RunDir::~RunDir() {
  if (lock_fd_ >= 0) ::close(lock_fd_);  // releases the lock
  spdlog::default_logger()->flush();
  // Restore a console-only logger so log.txt is closed with the run.
  spdlog::set_default_logger(std::make_shared<spdlog::logger>(
      "otql", std::make_shared<spdlog::sinks::stderr_color_sink_mt>()));
}

double RunDir::elapsed_s() const {
  return offset_s_ + std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void RunDir::log_metrics(int64_t step, const std::vector<std::pair<std::string, double>>& scalars) {
  if (!metrics_.is_open() && fs::exists(file("metrics.csv")) && fs::file_size(file("metrics.csv")) > 0) {
    // A resumed run continues the columns of the existing file.
    std::ifstream in(file("metrics.csv"));
    std::string header;
    std::getline(in, header);
    std::stringstream cols(header);
    for (std::string c; std::getline(cols, c, ',');) columns_.push_back(c);
    columns_.erase(columns_.begin(), columns_.begin() + std::min<size_t>(2, columns_.size()));  // step, wall_time_s
    metrics_.open(file("metrics.csv"), std::ios::out | std::ios::app);
    columns_from_file_ = true;
  }
  if (!metrics_.is_open()) {
    metrics_.open(file("metrics.csv"), std::ios::out | std::ios::trunc);
    metrics_ << "step,wall_time_s";
    for (const auto& [k, v] : scalars) {
      columns_.push_back(k);
      metrics_ << "," << k;
    }
    metrics_ << "\n";
  }
  std::vector<double> values;
  if (columns_from_file_) {
    // A run resumed by another binary may log a metric its file's header lacks (not logged,
    // said once) or miss one it has (nan): the file keeps its one header and the run goes on.
    std::string dropped;
    for (const auto& c : columns_) {
      auto it = std::find_if(scalars.begin(), scalars.end(), [&](const auto& kv) { return kv.first == c; });
      values.push_back(it == scalars.end() ? std::numeric_limits<double>::quiet_NaN() : it->second);
    }
    for (const auto& kv : scalars)
      if (std::find(columns_.begin(), columns_.end(), kv.first) == columns_.end())
        dropped += (dropped.empty() ? "" : ", ") + kv.first;
    if (!dropped.empty() && !warned_columns_) {
      spdlog::warn("{}: metrics that the resumed file's header lacks are not logged: {}", file("metrics.csv"), dropped);
      warned_columns_ = true;
    }
  } else {
    if (scalars.size() != columns_.size())
      throw std::logic_error("metrics.csv: row has " + std::to_string(scalars.size()) + " columns, header has " +
                             std::to_string(columns_.size()));
    for (size_t i = 0; i < scalars.size(); ++i) {
      if (scalars[i].first != columns_[i]) throw std::logic_error("metrics.csv: column order changed: " + scalars[i].first);
      values.push_back(scalars[i].second);
    }
  }
  metrics_ << step << "," << elapsed_s();
  for (double v : values) metrics_ << "," << v;
  metrics_ << "\n";
  metrics_.flush();
  if (!metrics_) throw IoError(file("metrics.csv") + ": the row of step " + std::to_string(step) +
                               " could not be written (disk full?); earlier rows are intact");
}

void RunDir::write_summary(const Json& summary) const { write_file_atomic(file("summary.json"), summary.dump() + "\n"); }

Progress::Progress(std::string label, int64_t total, double interval_s)
    : label_(std::move(label)), total_(total), interval_s_(interval_s) {
  start_ = last_ = std::chrono::steady_clock::now();
}

double Progress::elapsed_s() const {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
}

void Progress::update(int64_t done, const std::string& extra) {
  const auto now = std::chrono::steady_clock::now();
  const bool last = done >= total_;
  if (!last && std::chrono::duration<double>(now - last_).count() < interval_s_) return;
  last_ = now;
  const double el = elapsed_s();
  const double rate = el > 0 ? done / el : 0.0;
  const double eta = rate > 0 ? (total_ - done) / rate : 0.0;
  spdlog::info("{} {}/{} ({:.0f}%) {:.1f} it/s, ETA {:.0f}s {}", label_, done, total_,
               100.0 * done / std::max<int64_t>(total_, 1), rate, eta, extra);
}

}  // namespace otql
