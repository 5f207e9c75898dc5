// The YAML-configured runner: `otql train --config FILE [key=value ...]`.
// Modes now: offline (N gradient steps on a dataset, periodic evaluation). The online,
// offline_to_online and rounds modes are the next milestone.
#pragma once

#include <string>

#include "agents/agent.h"
#include "otql/json.h"
#include "otql/config.h"
#include "otql/runtime.h"

namespace otql {

class RunDir;

struct RunnerConfig {
  std::string mode = "offline";
  int64_t steps = 20000;
  int64_t batch = 256;
  int64_t horizon = 5;       // action chunk length H
  double gamma = 0.99;
  double offline_ratio = 0.5;
  int64_t log_every = 500;
  int64_t eval_every = 5000;
  int64_t eval_episodes = 20;
  int64_t checkpoint_every = 5000;

  template <class V>
  void visit(V& v) {
    v("mode", mode, one_of({"offline"}));
    v("steps", steps, at_least(1));
    v("batch", batch, at_least(2));
    v("horizon", horizon, at_least(1));
    v("gamma", gamma, in_range(0, 1));
    v("offline_ratio", offline_ratio, in_range(0, 1));
    v("log_every", log_every, at_least(1));
    v("eval_every", eval_every, at_least(1));
    v("eval_episodes", eval_episodes, at_least(1));
    v("checkpoint_every", checkpoint_every, at_least(1));
  }
};

struct DatasetConfig {
  std::string path;
  template <class V>
  void visit(V& v) {
    v("path", path);
  }
};

struct TrainConfig {
  RuntimeConfig runtime;
  std::string task = "pointmaze-medium-task1";
  DatasetConfig dataset;
  AgentSection agent;
  RunnerConfig runner;

  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v("task", task);
    v.section("dataset", dataset);
    v.section("agent", agent);
    v.section("runner", runner);
  }
};

// Evaluation over `episodes` episodes of `task`, all envs stepped in lockstep so the policy
// runs batched: success rate, mean return and length, NFE per action, wall time per chunk.
struct EvalResult {
  double success_rate = 0, mean_return = 0, mean_length = 0, nfe_per_action = 0, ms_per_chunk = 0;
  int64_t unstable = 0;
};
// The result's figures as JSON fields appended to `j` (summary.json, `otql eval --json`).
void add_eval_fields(Json& j, const EvalResult& r);

EvalResult evaluate(Agent& agent, const std::string& task, int64_t episodes, int64_t horizon, uint64_t seed,
                    const torch::Device& device);

void run_training(const TrainConfig& cfg, const torch::Device& device, RunDir& run_dir);

// Writes the agent's model and optimizers to `path` atomically (temp + rename).
void save_checkpoint(Agent& agent, const std::string& path);
// Restores what save_checkpoint wrote (model, and optimizers when present); throws
// std::invalid_argument naming the file if it cannot be read or does not fit the agent.
void load_checkpoint(Agent& agent, const std::string& path);

// Re-creates the agent of a run directory (its config.yaml) and loads `checkpoint`
// (default: the one named by checkpoints/last).
std::unique_ptr<Agent> load_run_agent(const std::string& run_dir, const std::string& checkpoint, TrainConfig& cfg,
                                      const torch::Device& device);

}  // namespace otql
