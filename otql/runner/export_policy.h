// `otql export`: a run's policy as one TorchScript file that runs without otql (Python:
// torch.jit.load). The module rebuilds the agent's act() from its ActPath (agents/agent.h):
//   forward(obs float32 [B, obs_dim], noise float32 [B, num_samples, horizon·act_dim])
//     → action chunks [B, horizon, act_dim]
//   act(obs, seed: int): the same with noise drawn after torch.manual_seed(seed)
// with the observation normalization, Euler at the run's NFE, clipping and best-of-N inside.
// It also carries metadata attributes (format_version, agent, task, kind, obs_dim, act_dim,
// horizon, nfe, num_samples, noise_dim, checkpoint, doc) and examples: example_obs,
// example_noise and the actions the C++ agent's own act_from_noise() gave for them
// (example_actions), and example_seed with example_seed_actions (the agent's act() after
// torch::manual_seed(example_seed)). Before the file is written, it is loaded back in LibTorch
// and must reproduce both.
#pragma once

#include <string>

namespace otql {

struct ExportResult {
  std::string agent, kind, checkpoint;
  int64_t examples = 0, bytes = 0;
  double forward_diff = 0, act_diff = 0;  // max |Δ| of the reloaded module against the agent
};

// Throws ConfigError for a run this cannot export (obs_mode pixels, flow.architecture
// action_head), std::invalid_argument for a missing or damaged run directory or checkpoint
// (`checkpoint`: a file name in <run>/checkpoints/ or a path; empty: checkpoints/last),
// IoError when `out` cannot be written.
ExportResult export_policy(const std::string& run_dir, const std::string& checkpoint, const std::string& out);

// `otql export --agent-only`: a copy of the run that holds only what acting needs: out_dir gets
// the run's config.yaml and checkpoints/<name> with the agent alone (networks, normalizer,
// optimizers and the runner's counters; no replay buffer or collector), named by checkpoints/last. The copy
// loads wherever a run directory is read for acting (`otql eval`, `otql collect expert=`,
// `otql oracle`), but cannot be resumed. Any agent (no ActPath needed). Throws as export_policy;
// std::invalid_argument if out_dir exists. Returns the checkpoint's size in bytes.
int64_t export_agent_only(const std::string& run_dir, const std::string& checkpoint, const std::string& out_dir);

struct TrainConfig;
class Agent;
// The same module, as bytes, from an agent in memory (`otql serve`'s hot swaps): `cfg` is the
// run's config, `checkpoint` the name recorded in the module. The global CPU random stream is
// left as it was (the self-check draws from it), so a training run is not perturbed. Throws as
// export_policy (ConfigError for an agent without an ActPath or a non-MLP flow).
std::string export_agent_bytes(Agent& agent, const TrainConfig& cfg, const std::string& checkpoint,
                               ExportResult* result = nullptr);

}  // namespace otql
