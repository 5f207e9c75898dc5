// A served policy: the TorchScript module of `otql export` (otql/runner/export_policy.h), loaded
// once and never changed; a hot swap replaces the whole object (PolicyHolder), so a batch that
// took the old one finishes with it.
#pragma once

#include <torch/script.h>

#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

#include "otql/serve/spec.h"

namespace otql::serve {

class ServedPolicy {
 public:
  // `torchscript`: the bytes `otql export` writes; throws std::invalid_argument for a module
  // that is not an otql policy (no format_version / obs_dim / ... attributes).
  ServedPolicy(const std::string& torchscript, uint64_t version, std::string source);
  static std::shared_ptr<const ServedPolicy> from_file(const std::string& path, uint64_t version);
  // The policy of a run directory (`checkpoint`: a name in <run>/checkpoints/ or a path; empty:
  // checkpoints/last), exported in memory as `otql export` does (with its self-check).
  static std::shared_ptr<const ServedPolicy> from_run(const std::string& run_dir, const std::string& checkpoint,
                                                      uint64_t version);

  const PolicySpec& spec() const { return spec_; }
  uint64_t version() const { return version_; }

  // obs [B, state_dim] float32 → chunks [B, horizon, action_dim]. Row i's noise is drawn from a
  // generator seeded with seeds[i] when it is set (the same noise as torch::manual_seed(seed)
  // then the agent's act() on that one row), else from `gen` (rows in order, one draw).
  torch::Tensor act(const torch::Tensor& obs, const std::vector<std::optional<uint64_t>>& seeds,
                    at::Generator& gen) const;

 private:
  mutable std::mutex mu_;
  mutable torch::jit::Module module_;
  PolicySpec spec_;
  uint64_t version_;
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
