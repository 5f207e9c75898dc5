// The training loop behind run_training (otql/runner/train.h): one class, its parts in
// files by concern. trainer.cpp: setup, resume, the step loop, the online phase, checkpoints;
// trainer_rounds.cpp: the rounds protocol (simulated and external); trainer_report.cpp: log
// rows, console progress, evaluations (eval.csv, TensorBoard) and summary.json. Internal to
// otql/runner/.
#pragma once

#include <chrono>
#include <memory>
#include <optional>

#include "otql/core/run_dir.h"
#include "otql/runner/checkpoint.h"
#include "otql/runner/rollout.h"
#include "otql/runner/tensorboard.h"
#include "otql/runner/train.h"

namespace otql {

// One training run: the phases of the configured mode, driven by the counters in TrainState
// so that a resumed run picks up exactly where its checkpoint left off.
class Trainer {
 public:
  Trainer(const TrainConfig& cfg, const torch::Device& device, RunDir& run_dir, EpisodeSource* source)
      : cfg_(cfg), rc_(cfg.runner), device_(device), run_dir_(run_dir), source_(source) {}

  // Trains (from checkpoints/last with `resume`) to the end of the configured budget and
  // returns the summary written to summary.json.
  Json run(bool resume);

 private:
  // trainer.cpp
  void setup();
  void restore();
  const ReplayBuffer* online_buffer() const { return rc_.mode == "offline" ? nullptr : buffer_.get(); }
  ReplayBuffer* online_buffer() { return rc_.mode == "offline" ? nullptr : buffer_.get(); }
  // One gradient step, then whatever the schedule asks for at the new step count.
  void step_once();
  void update();
  void after(int64_t before);
  void online_phase();
  // SIGTERM / SIGINT (otql/core/stop_signal.h): the state between two steps is checkpointed, as
  // a periodic checkpoint would be, so `--resume` continues exactly; then the run stops.
  void stop_if_signalled();
  void checkpoint_now();
  // runner.keep_checkpoints: the newest N step_*.pt stay (with their .crc32), older ones go;
  // checkpoints/last always names a kept one, best.pt is not counted.
  void prune_checkpoints() const;

  // trainer_rounds.cpp
  void rounds_phase(int64_t offline_steps);
  // rounds.source: external. Before each round the current policy is checkpointed and served
  // as version <rounds done> (so a restarted run serves the same policy under the same version);
  // then the round's episodes are read from the source in arrival order, however long they take.
  // A run resumed mid-round re-reads that round's episodes from the store (the checkpoint holds
  // the buffer as it was before the round).
  void external_rounds_phase(int64_t offline_steps);
  // The rounds' episodes as a dataset (frames included) for a later stage's dataset.extra_paths.
  void save_rollouts();

  // trainer_report.cpp
  void log_row();
  // Gradient steps the whole command will take (the online phase's from its env steps), for
  // the progress and ETA of the console lines.
  int64_t planned_steps() const;
  // "step/total (p%), ETA 12m30s": from this segment's wall time per step, evaluations included.
  std::string progress() const;
  // Between log rows, a line at least every kHeartbeatS so that a slow run never looks hung.
  void heartbeat();
  static double seconds_since(std::chrono::steady_clock::time_point t);
  void evaluate_now();
  static Json row_json(const std::optional<EvalRow>& e);
  Json write_summary();

  const TrainConfig& cfg_;
  const RunnerConfig& rc_;
  torch::Device device_;
  RunDir& run_dir_;
  std::unique_ptr<Env> env_;
  std::unique_ptr<ReplayBuffer> buffer_;
  std::unique_ptr<EventWriter> tb_;  // runner.tensorboard: <run>/tb/events.out.tfevents.*
  std::unique_ptr<Agent> agent_;
  std::unique_ptr<Collector> collector_;
  EpisodeSource* source_ = nullptr;
  TrainState st_;
  std::chrono::steady_clock::time_point segment_start_, last_console_;
  int64_t segment_step0_ = 0;
  static constexpr double kHeartbeatS = 60;
};

// A pixel run reads the dataset's frames unless the dataset only gives statistics (online).
inline bool reads_dataset_frames(const TrainConfig& cfg) { return cfg.observation.pixels() && cfg.runner.mode != "online"; }

}  // namespace otql
