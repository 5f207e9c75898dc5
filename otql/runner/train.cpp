// run_training: the checks, then the Trainer (trainer.h) for the configured mode.
#include "otql/runner/train.h"

#include "otql/core/config.h"
#include "otql/runner/trainer.h"

namespace otql {

Json run_training(const TrainConfig& cfg, const torch::Device& device, RunDir& run_dir, bool resume,
                  EpisodeSource* source) {
  validate_train_config(cfg, run_dir.file("config.yaml"));
  if (cfg.runner.mode == "rounds" && cfg.runner.rounds.source == "external" && !source)
    throw ConfigError(run_dir.file("config.yaml") + ": runner.rounds.source: external needs the episode server");
  return Trainer(cfg, device, run_dir, source).run(resume);
}

}  // namespace otql
