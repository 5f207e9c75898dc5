// Evaluation settings of a run: the starts' seed per step, the rollout options, the JSON
// fields of a result, and the defaults of run files from before a key existed (train.h).
#include "otql/runner/train.h"

#include <yaml-cpp/yaml.h>

namespace otql {

void add_eval_fields(Json& j, const EvalResult& r) {
  j.set("success_rate", r.success_rate);
  j.set("mean_return", r.mean_return);
  j.set("mean_length", r.mean_length);
  j.set("nfe_per_action", r.nfe_per_action);
  j.set("ms_per_chunk", r.ms_per_chunk);
  j.set("unstable_episodes", r.unstable);
  j.set("progress", r.mean_progress);
}

void apply_run_file_defaults(TrainConfig& cfg, const std::string& file) {
  const YAML::Node root = YAML::LoadFile(file);
  if (!(root["runner"] && root["runner"]["eval_starts"])) cfg.runner.eval_starts = "fixed";
}

uint64_t eval_seed(const TrainConfig& cfg, int64_t step) {
  const uint64_t run = uint64_t(cfg.runtime.seed);
  if (cfg.runner.eval_starts == "fixed") return run + 1;
  // splitmix64 of (run, step): distinct, well-spread start seeds per evaluation.
  uint64_t z = (run + 1) * 0x9E3779B97F4A7C15ull + uint64_t(step) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ull;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBull;
  return (z ^ (z >> 31)) >> 16;  // well inside the episode seeds' range (seed·100003 + e)
}

RolloutOptions eval_options(const TrainConfig& cfg, uint64_t seed) {
  RolloutOptions o;
  o.episodes = cfg.runner.eval_episodes;
  o.num_envs = cfg.runner.eval_envs;
  o.horizon = cfg.runner.horizon;
  o.seed = seed;
  o.threads = torch::get_num_threads();
  o.pixels = cfg.observation.spec();
  return o;
}

}  // namespace otql
