// Trainer: metrics rows, console progress, evaluations (eval.csv, TensorBoard, the best one)
// and summary.json (trainer.h).
#include "otql/runner/trainer.h"

#include <spdlog/spdlog.h>

#include <sys/resource.h>

#include <filesystem>
#include <fstream>

#include "otql/core/errors.h"
#include "otql/core/machine.h"

namespace fs = std::filesystem;

namespace otql {

void Trainer::log_row() {
  if (st_.acc_n == 0) return;
  auto row = st_.acc;
  for (auto& kv : row) kv.second /= double(st_.acc_n);
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - segment_start_).count();
  row.push_back({"steps_per_s", double(st_.step - segment_step0_) / std::max(el, 1e-9)});
  row.push_back({"env_steps", double(st_.env_steps)});
  row.push_back({"episodes", double(st_.episodes)});
  row.push_back({"train_success", st_.episodes ? double(st_.train_successes) / double(st_.episodes) : 0.0});
  run_dir_.log_metrics(st_.step, row);
  if (tb_) {
    auto tagged = row;
    for (auto& kv : tagged) kv.first = "train/" + kv.first;
    tb_->scalars(st_.step, tagged);
  }
  spdlog::info("step {}: {} {:.4f}, {:.1f} steps/s, {} env steps, {}", st_.step, row[0].first, row[0].second,
               row[row.size() - 4].second, st_.env_steps, progress());
  last_console_ = std::chrono::steady_clock::now();
  for (auto& kv : st_.acc) kv.second = 0;
  st_.acc_n = 0;
}

// Gradient steps the whole command will take (the online phase's from its env steps), for
// the progress and ETA of the console lines.
int64_t Trainer::planned_steps() const {
  const int64_t offline = rc_.mode == "online" ? 0 : rc_.steps;
  const auto& on = rc_.online;
  const int64_t chunks = (std::max<int64_t>(0, on.env_steps - on.warmup_steps) + rc_.horizon - 1) / rc_.horizon;
  if (rc_.mode == "online" || rc_.mode == "offline_to_online") return offline + on.utd * chunks;
  if (rc_.mode == "rounds") {
    const auto& ro = rc_.rounds;
    return offline + (ro.total_episodes + ro.episodes_per_round - 1) / ro.episodes_per_round * ro.steps_per_round;
  }
  return offline;
}

// "step/total (p%), ETA 12m30s": from this segment's wall time per step, evaluations included.
std::string Trainer::progress() const {
  const int64_t total = std::max<int64_t>(planned_steps(), 1), done = st_.step - segment_step0_;
  const double el = seconds_since(segment_start_);
  std::string eta = "ETA -";
  if (done > 0) {
    const auto left = int64_t(std::llround(el / double(done) * double(std::max<int64_t>(0, total - st_.step))));
    eta = left >= 3600 ? fmt::format("ETA {}h{:02d}m", left / 3600, left / 60 % 60)
                       : fmt::format("ETA {}m{:02d}s", left / 60, left % 60);
  }
  return fmt::format("{}/{} ({:.0f}%), {}", st_.step, total, 100.0 * double(st_.step) / double(total), eta);
}

// Between log rows, a line at least every kHeartbeatS so that a slow run never looks hung.
void Trainer::heartbeat() {
  spdlog::info("step {}: {} env steps, {}", st_.step, st_.env_steps, progress());
  last_console_ = std::chrono::steady_clock::now();
}

double Trainer::seconds_since(std::chrono::steady_clock::time_point t) {
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t).count();
}

void Trainer::evaluate_now() {
  const auto r = evaluate(*agent_, cfg_.task, eval_options(cfg_, eval_seed(cfg_, st_.step)), device_);
  const bool fresh = !fs::exists(run_dir_.file("eval.csv"));
  // A run resumed from before the progress column existed keeps its file's columns.
  bool with_progress = true;
  if (!fresh) {
    std::ifstream in(run_dir_.file("eval.csv"));
    std::string header;
    std::getline(in, header);
    with_progress = header.find(",progress") != std::string::npos;
  }
  std::ofstream csv(run_dir_.file("eval.csv"), std::ios::app);
  if (fresh)
    csv << "step,env_steps,episodes,wall_time_s,success_rate,mean_return,mean_length,nfe_per_action,ms_per_chunk,"
           "unstable,progress\n";
  csv << st_.step << "," << st_.env_steps << "," << st_.episodes << "," << run_dir_.elapsed_s() << ","
      << r.success_rate << "," << r.mean_return << "," << r.mean_length << "," << r.nfe_per_action << ","
      << r.ms_per_chunk << "," << r.unstable;
  if (with_progress) csv << "," << r.mean_progress;
  csv << "\n";
  csv.flush();
  if (!csv) throw IoError(run_dir_.file("eval.csv") + ": the evaluation of step " + std::to_string(st_.step) +
                          " could not be written (disk full?); earlier rows are intact");
  if (tb_)
    tb_->scalars(st_.step, {{"eval/success_rate", r.success_rate}, {"eval/mean_return", r.mean_return},
                            {"eval/mean_length", r.mean_length}, {"eval/progress", r.mean_progress},
                            {"eval/ms_per_chunk", r.ms_per_chunk}, {"eval/env_steps", double(st_.env_steps)}});
  spdlog::info("eval step {}: success {:.2f}, progress {:.2f}, return {:.1f}, length {:.0f}, {:.2f} ms/chunk", st_.step,
               r.success_rate, r.mean_progress, r.mean_return, r.mean_length, r.ms_per_chunk);
  last_console_ = std::chrono::steady_clock::now();
  st_.last = EvalRow{st_.step, st_.env_steps, st_.episodes, r};
  if (!st_.best || r.success_rate > st_.best->r.success_rate) {
    st_.best = st_.last;
    if (rc_.keep_best_checkpoint) save_checkpoint(run_dir_.file("checkpoints/best.pt"), *agent_, &st_, nullptr, nullptr, device_);
  }
}

Json Trainer::row_json(const std::optional<EvalRow>& e) {
  Json j = Json::object();
  if (!e) return j;
  j.set("step", e->step);
  j.set("env_steps", e->env_steps);
  j.set("episodes", e->episodes);
  add_eval_fields(j, e->r);
  return j;
}

Json Trainer::write_summary() {
  const double el = std::chrono::duration<double>(std::chrono::steady_clock::now() - segment_start_).count();
  Json summary = Json::object();
  summary.set("task", cfg_.task);
  summary.set("agent", cfg_.agent.name);
  summary.set("mode", rc_.mode);
  summary.set("seed", cfg_.runtime.seed);
  summary.set("steps", st_.step);
  summary.set("env_steps", st_.env_steps);
  summary.set("episodes", st_.episodes);
  summary.set("train_successes", st_.train_successes);  // successes among the collected episodes
  summary.set("final", row_json(st_.last));
  summary.set("best", row_json(st_.best));
  summary.set("wall_time_s", run_dir_.elapsed_s());
  summary.set("gradient_steps_per_s", double(st_.step - segment_step0_) / std::max(el, 1e-9));
  // Memory: each transition is stored once (chunks are gathered at sampling time).
  summary.set("buffer_bytes_per_transition", buffer_->bytes_per_transition());
  summary.set("buffer_transitions", buffer_->offline_size() + buffer_->online_size());
  rusage ru{};
  getrusage(RUSAGE_SELF, &ru);
  summary.set("peak_rss_mb", double(ru.ru_maxrss) / 1024.0);  // ru_maxrss is in KiB on Linux
  summary.set("machine", machine_info());
  run_dir_.write_summary(summary);
  return summary;
}

}  // namespace otql
