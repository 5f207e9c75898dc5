// E environments of one task stepped in lockstep on worker threads, so that the policy runs
// batched over E observations. Tasks share one compiled mjModel (make_task); each env owns
// its mjData, so envs step in parallel without locks. Results do not depend on the thread
// count: each env's trajectory is computed by one thread from its own state.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"

namespace otql {

class VecEnv {
 public:
  // `pixels` (enabled): every env renders its cameras after each reset and step.
  VecEnv(const std::string& task, int64_t num_envs, int threads, const PixelSpec& pixels = {});

  int64_t size() const { return int64_t(envs_.size()); }
  Env& env(int64_t e) { return *envs_[size_t(e)]; }
  int obs_dim() const { return envs_.front()->observation_space().dim; }
  int act_dim() const { return envs_.front()->action_space().dim; }
  int64_t image_bytes() const { return envs_.front()->image_bytes(); }
  void set_threads(int threads) { threads_ = threads; }

  // For every env e with active[e]: runs the chunk actions[e·H·da ...] from obs[e·do ...],
  // leaving the last observation there and the outcome in results[e]; traces (optional,
  // one per env) get the executed steps. Inactive envs are left untouched.
  void run_chunks(const float* actions, int horizon, double gamma, const std::vector<char>& active, float* obs,
                  std::vector<ChunkResult>& results, std::vector<Trace>* traces = nullptr);

 private:
  std::vector<std::unique_ptr<Env>> envs_;
  int threads_ = 1;
};

}  // namespace otql
