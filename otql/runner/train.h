// The YAML-configured runner: `otql train --config FILE [key=value ...]`. Modes:
//   offline            runner.steps gradient steps on the dataset
//   online             online.warmup_steps env steps of the base policy (no updates), then
//                      env chunks interleaved with online.utd updates per chunk, until
//                      online.env_steps; the dataset (optional) only gives normalization stats
//   offline_to_online  offline, then online with the dataset kept in the buffer
//                      (runner.offline_ratio of each batch)
//   rounds             the real-robot protocol: optional runner.steps on the dataset, then
//                      repeat {collect rounds.episodes_per_round episodes with the current
//                      policy, train rounds.steps_per_round steps} until rounds.total_episodes;
//                      rounds.source: external takes the episodes from a robot through the
//                      gRPC server (otql/serve/) instead of the simulated task, and serves each
//                      round's new policy to it (an EpisodeSource given to run_training)
// Evaluation, logging and checkpoints are scheduled in gradient steps.
#pragma once

#include <string>

#include "agents/agent.h"
#include "agents/vla.h"
#include "envs/registry.h"
#include "otql/core/config.h"
#include "otql/core/json.h"
#include "otql/data/dataset.h"
#include "otql/runner/checkpoint.h"
#include "otql/runner/serve_config.h"
#include "otql/core/runtime.h"

namespace otql {

class RunDir;

struct OnlineConfig {
  int64_t env_steps = 100000;   // environment steps of the online phase
  int64_t warmup_steps = 5000;  // first env steps: no updates
  std::string warmup_policy = "agent";  // who acts in them: the agent (base policy) | uniform actions (SAC's start)
  int64_t num_envs = 1;         // collection envs stepped in lockstep
  int64_t utd = 1;              // gradient updates per collected action chunk
  int64_t capacity = 1000000;   // online part of the replay buffer (ring)
  template <class V>
  void visit(V& v) {
    v("env_steps", env_steps, at_least(1));
    v("warmup_steps", warmup_steps, at_least(0));
    v("warmup_policy", warmup_policy, one_of({"agent", "uniform"}));
    v("num_envs", num_envs, at_least(1));
    v("utd", utd, at_least(1));
    v("capacity", capacity, at_least(1));
  }
};

struct RoundsConfig {
  int64_t episodes_per_round = 10;
  int64_t steps_per_round = 1000;
  int64_t total_episodes = 50;
  std::string source = "sim";  // sim: the runner rolls out the task; external: episodes arrive via otql/serve
  std::string save_rollouts;  // write the collected episodes (with frames) as a dataset here; empty: no
  template <class V>
  void visit(V& v) {
    v("source", source, one_of({"sim", "external"}));
    v("episodes_per_round", episodes_per_round, at_least(1));
    v("steps_per_round", steps_per_round, at_least(0));
    v("total_episodes", total_episodes, at_least(1));
    v("save_rollouts", save_rollouts, file_path());
  }
};

struct RunnerConfig {
  std::string mode = "offline";
  int64_t steps = 20000;      // gradient steps on the dataset (offline phase)
  int64_t batch = 256;
  int64_t horizon = 5;        // action chunk length H
  double gamma = 0.99;
  double offline_ratio = 0.5;
  bool sparse_reward = false;  // rewards -1 until the whole task is solved (qc/qam `--sparse`)
  int64_t log_every = 500;
  int64_t eval_every = 5000;
  int64_t eval_episodes = 20;
  int64_t eval_envs = 0;      // envs stepped at once in evaluation; 0: one per episode
  // fresh: every evaluation draws its own starts, seeded from (runtime.seed, step) (fql resets
  // afresh per episode); fixed: every evaluation reuses the same starts (runtime.seed + 1; the
  // project's rule before 2026-12-24).
  std::string eval_starts = "fresh";
  // dataset: the networks see observations standardized by the data's mean and std (std
  // floored at 0.01); none: raw observations, as the references (fql, qc, qam) feed them.
  std::string obs_normalization = "dataset";
  int64_t checkpoint_every = 5000;
  int64_t keep_checkpoints = 0;       // keep the newest N step_*.pt (0: all)
  bool keep_best_checkpoint = false;  // also write checkpoints/best.pt (the agent) at each new best evaluation
  bool tensorboard = true;            // TensorBoard event files in <run>/tb/ (otql/runner/tensorboard.h)
  OnlineConfig online;
  RoundsConfig rounds;

  template <class V>
  void visit(V& v) {
    v("mode", mode, one_of({"offline", "online", "offline_to_online", "rounds"}));
    v("steps", steps, at_least(0));
    v("batch", batch, at_least(2));
    v("horizon", horizon, at_least(1));
    v("gamma", gamma, in_range(0, 1));
    v("offline_ratio", offline_ratio, in_range(0, 1));
    v("sparse_reward", sparse_reward);
    v("log_every", log_every, at_least(1));
    v("eval_every", eval_every, at_least(0));  // 0: no evaluation
    v("eval_episodes", eval_episodes, at_least(1));
    v("eval_envs", eval_envs, at_least(0));
    v("eval_starts", eval_starts, one_of({"fresh", "fixed"}));
    v("obs_normalization", obs_normalization, one_of({"dataset", "none"}));
    v("checkpoint_every", checkpoint_every, at_least(1));
    v("keep_checkpoints", keep_checkpoints, at_least(0));
    v("keep_best_checkpoint", keep_best_checkpoint);
    v("tensorboard", tensorboard);
    v.section("online", online);
    v.section("rounds", rounds);
  }
};

struct DatasetConfig {
  std::string path;
  std::vector<std::string> extra_paths;  // more datasets of the same task appended to the offline part
  // A dataset whose `task` attribute names another maze or task family than `task` is refused
  // (exit 2); true accepts it (data collected for one task family, trained on another on purpose).
  bool any_task = false;
  template <class V>
  void visit(V& v) {
    v("path", path, file_path());
    v("extra_paths", extra_paths, file_path());
    v("any_task", any_task);
  }
};

struct TrainConfig {
  RuntimeConfig runtime;
  std::string task = "pointmaze-medium-task1";
  MazeConfig maze;  // optional custom grid (envs/registry.h)
  ObservationConfig observation;  // obs_mode / image_size / cameras (pixel runs)
  DatasetConfig dataset;
  AgentSection agent;
  RunnerConfig runner;
  ServeConfig serve;  // rounds.source: external: the server the robot talks to
  VLAConfig vla;  // vla.backbone set: the agent behind a frozen vision-language backbone (agents/vla.h)

  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v("task", task);
    observation.visit(v);
    v.section("maze", maze);
    v.section("dataset", dataset);
    v.section("agent", agent);
    v.section("runner", runner);
    v.section("serve", serve);
    v.section("vla", vla);
  }
};

// A run's config.yaml (`file`) from before a key existed keeps the behaviour it ran with:
// runner.eval_starts absent means the fixed starts of those runs. For resumed runs and
// re-evaluations.
void apply_run_file_defaults(TrainConfig& cfg, const std::string& file);

// The seed of the evaluation after `step` gradient steps (runner.eval_starts): the same for a
// resumed run as for an uninterrupted one, and in `otql eval` of that step's checkpoint.
uint64_t eval_seed(const TrainConfig& cfg, int64_t step);


// rounds.source: external: one episode as the robot sent it (the dataset layout, one episode).
struct ExternalEpisode {
  TransitionData data;  // terminals[t]: the task was solved by action t; rewards as sent
  bool demo = false;
  uint64_t policy_version = 0;  // what the client says produced it
};

// Where rounds.source: external gets its episodes and sends its policies (otql/serve/ has the
// gRPC one; tests may give their own).
class EpisodeSource {
 public:
  virtual ~EpisodeSource() = default;
  // From now on every request is answered by `agent` as it is now (a snapshot), as `version`.
  virtual void publish(Agent& agent, const TrainConfig& cfg, uint64_t version) = 0;
  // Blocks until the store holds episode `index` (0-based, in arrival order) and returns it.
  virtual ExternalEpisode wait_episode(int64_t index) = 0;
};

// Checks what can be checked before a run directory exists: the task, the observation keys,
// the agent (built once: every constructor check), the mode's needs and the dataset's header
// (H5Error naming the file and the key); throws ConfigError naming `config_file` and the key.
// `contents`: also read every dataset's values (NaN/Inf, action range, episode flags, next
// observations that do not follow; frames skipped), so that bad data stop before a run directory
// exists: `otql train` does this once before it creates one (a second read of the data).
void validate_train_config(const TrainConfig& cfg, const std::string& config_file, bool contents = false);

// Runs (or, with `resume`, continues from checkpoints/last) the configured training.
// Returns the summary it wrote to summary.json.
// rounds.source: external needs `source` (ConfigError without it).
Json run_training(const TrainConfig& cfg, const torch::Device& device, RunDir& run_dir, bool resume = false,
                  EpisodeSource* source = nullptr);

// The result's figures as JSON fields appended to `j` (summary.json, `otql eval --json`).
void add_eval_fields(Json& j, const EvalResult& r);

// Re-creates the agent of a run directory (its config.yaml, then `overrides` "key=value" on
// top: inference settings such as agent.flow.nfe; a key that changes a network's shape fails
// at the checkpoint load) and loads `checkpoint` (default: the one named by checkpoints/last);
// `step`, when given, receives the checkpoint's gradient step.
std::unique_ptr<Agent> load_run_agent(const std::string& run_dir, const std::string& checkpoint, TrainConfig& cfg,
                                      const torch::Device& device, const std::vector<std::string>& overrides = {},
                                      int64_t* step = nullptr);

// The run's agent for `env` and `ctx` (the task's): the configured agent, or with vla.backbone
// set that agent built for the backbone's features inside a VLAAgent. Throws
// std::invalid_argument naming the key (a backbone error names vla.backbone and the file).
std::unique_ptr<Agent> make_run_agent(const TrainConfig& cfg, const Env& env, AgentContext ctx,
                                      const AgentParams& params);

// A deep copy of `agent` (the run's agent for `cfg`, any device) on the CPU: the same networks
// and buffers, built without moving the CPU random stream. What `otql serve` answers with while
// `agent` goes on training (rounds.source: external).
std::unique_ptr<Agent> copy_run_agent(const TrainConfig& cfg, Agent& agent);

// The evaluation settings of a run config.
RolloutOptions eval_options(const TrainConfig& cfg, uint64_t seed);

}  // namespace otql
