// A served policy, loaded once and never changed; a hot swap replaces the whole object
// (PolicyHolder), so a batch that took the old one finishes with it. Two backends:
//   torchscript  the module `otql export` writes (otql/runner/export_policy.h): state-only
//                policies, LibTorch's GEMMs (`--policy FILE`, `serve.backend: torchscript`)
//   agent        the run's agent itself, rebuilt from its checkpoint (or copied from the
//                trainer's), answering through act_from_noise: the fused no-grad path of
//                `otql bench act` where the agent has one, and VLA policies (vla.backbone),
//                which take camera frames and a language instruction (`--run DIR`, the
//                default there, and rounds.source: external)
// Both take the noise from the server ([B, num_samples, noise_dim], seeded per request or from
// the server's stream), so a chunk is reproducible from its seed whichever backend answers.
#pragma once

#include <torch/script.h>

#include <atomic>
#include <memory>
#include <stdexcept>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "otql/serve/spec.h"

namespace otql {
class Agent;
class Env;
struct TrainConfig;
}  // namespace otql

namespace otql::serve {

// The served policy failed on a request (an exception, an output of the wrong shape or dtype,
// NaN/Inf): the server answers INTERNAL, not UNAVAILABLE (retrying will not help).
struct PolicyFailure : std::runtime_error {
  using std::runtime_error::runtime_error;
};

class ServedPolicy {
 public:
  // `torchscript`: the bytes `otql export` writes; throws std::invalid_argument for a module
  // that is not an otql policy (no format_version / obs_dim / ... attributes).
  ServedPolicy(const std::string& torchscript, uint64_t version, std::string source);
  // `agent`: a CPU agent of a run with config `cfg` that nothing else uses from now on. Throws
  // std::invalid_argument when its act() cannot be driven from given noise (probed once).
  ServedPolicy(std::unique_ptr<Agent> agent, const TrainConfig& cfg, uint64_t version, std::string source);
  ~ServedPolicy();
  static std::shared_ptr<const ServedPolicy> from_file(const std::string& path, uint64_t version);
  // The policy of a run directory (`checkpoint`: a name in <run>/checkpoints/ or a path; empty:
  // checkpoints/last). `backend`: "agent" (also "auto") rebuilds the run's agent; "torchscript"
  // exports it in memory as `otql export` does (with its self-check; state-only runs).
  static std::shared_ptr<const ServedPolicy> from_run(const std::string& run_dir, const std::string& checkpoint,
                                                      uint64_t version, const std::string& backend = "auto");

  const PolicySpec& spec() const { return spec_; }
  uint64_t version() const { return version_; }
  const std::string& backend() const { return backend_; }
  int64_t clipped_values() const { return clipped_.load(); }  // action values clipped to the bounds so far

  // An instruction as the policy's word ids [1, max_words] ("" = the policy's own); undefined
  // for a policy that takes none. Called on the request's own thread (otql serve), so that
  // tokenizing never holds up the batch.
  torch::Tensor encode_instruction(const std::string& text) const;

  // obs [B, state_dim] float32 → chunks [B, horizon, action_dim]. `images`: uint8 [B, bytes of
  // every camera of spec().cameras, one after the other, HWC] for a policy with cameras, else
  // undefined; `words`: [B, max_words] (encode_instruction of each row) for a policy that takes
  // an instruction, undefined otherwise (or for the policy's own on every row). Row i's noise is drawn from a generator seeded with seeds[i] when it is set
  // (the same noise as torch::manual_seed(seed) then the agent's act() on that one row), else
  // from `gen` (rows in order, one draw). The output is checked (shape [B, horizon, action_dim],
  // floats, finite: PolicyFailure otherwise) and clipped to spec().action_low / action_high.
  torch::Tensor act(const torch::Tensor& obs, const torch::Tensor& images, const torch::Tensor& words,
                    const std::vector<std::optional<uint64_t>>& seeds, at::Generator& gen) const;
  torch::Tensor act(const torch::Tensor& obs, const std::vector<std::optional<uint64_t>>& seeds, at::Generator& gen) const {
    return act(obs, {}, {}, seeds, gen);
  }

 private:
  torch::Tensor forward(const torch::Tensor& obs, const torch::Tensor& images, const torch::Tensor& words,
                        const torch::Tensor& noise) const;
  void set_bounds(const Env& env);
  void probe();
  torch::Tensor checked(const torch::Tensor& out, int64_t B) const;
  mutable std::mutex mu_;
  mutable std::atomic<int64_t> clipped_{0};
  torch::Tensor low_, high_;  // spec_.action_low / action_high, [action_dim] (set by probe())
  mutable torch::jit::Module module_;
  std::unique_ptr<Agent> agent_;
  PolicySpec spec_;
  uint64_t version_;
  std::string backend_;
};

class PolicyHolder {
 public:
  std::shared_ptr<const ServedPolicy> get() const {
    std::lock_guard<std::mutex> lock(mu_);
    return p_;
  }
  void set(std::shared_ptr<const ServedPolicy> p) {
    std::lock_guard<std::mutex> lock(mu_);
    p_ = std::move(p);
  }

 private:
  mutable std::mutex mu_;
  std::shared_ptr<const ServedPolicy> p_;
};

}  // namespace otql::serve
