#include "otql/serve/policy.h"

#include <ATen/CPUGeneratorImpl.h>

#include <filesystem>
#include <sstream>

#include "otql/core/files.h"
#include "otql/runner/export_policy.h"
#include "otql/runner/train.h"

namespace otql::serve {

ServedPolicy::ServedPolicy(const std::string& torchscript, uint64_t version, std::string source) : version_(version) {
  std::istringstream in(torchscript);
  try {
    module_ = torch::jit::load(in, torch::kCPU);
  } catch (const c10::Error& e) {
    throw std::invalid_argument(source + ": not a TorchScript file: " + e.what_without_backtrace());
  }
  module_.eval();
  for (const char* k : {"format_version", "obs_dim", "act_dim", "horizon", "num_samples", "noise_dim", "task", "agent"})
    if (!module_.hasattr(k))
      throw std::invalid_argument(source + ": not an otql policy (attribute '" + std::string(k) +
                                  "' missing; write one with `otql export`)");
  spec_.state_dim = module_.attr("obs_dim").toInt();
  spec_.action_dim = module_.attr("act_dim").toInt();
  spec_.horizon = module_.attr("horizon").toInt();
  spec_.num_samples = module_.attr("num_samples").toInt();
  spec_.noise_dim = module_.attr("noise_dim").toInt();
  spec_.task = module_.attr("task").toStringRef();
  spec_.agent = module_.attr("agent").toStringRef();
  spec_.source = std::move(source);
}

std::shared_ptr<const ServedPolicy> ServedPolicy::from_file(const std::string& path, uint64_t version) {
  require_regular_file(path, "--policy");
  return std::make_shared<const ServedPolicy>(read_file(path), version, path);
}

std::shared_ptr<const ServedPolicy> ServedPolicy::from_run(const std::string& run_dir, const std::string& checkpoint,
                                                           uint64_t version) {
  if (!std::filesystem::exists(run_dir + "/config.yaml"))
    throw std::invalid_argument("--run: " + run_dir + ": not a run directory (no config.yaml)");
  std::string ckpt = checkpoint;
  if (ckpt.empty()) {
    if (!std::filesystem::exists(run_dir + "/checkpoints/last"))
      throw std::invalid_argument("--run: " + run_dir + ": no checkpoint yet (checkpoints/last is missing)");
    ckpt = last_checkpoint(run_dir);
  } else if (ckpt.find('/') == std::string::npos) {
    ckpt = run_dir + "/checkpoints/" + ckpt;
  }
  if (!std::filesystem::exists(ckpt)) throw std::invalid_argument("--checkpoint: " + ckpt + ": no such file");
  TrainConfig cfg;
  auto agent = load_run_agent(run_dir, ckpt, cfg, torch::kCPU);
  const auto bytes = export_agent_bytes(*agent, cfg, std::filesystem::path(ckpt).filename().string());
  return std::make_shared<const ServedPolicy>(bytes, version, ckpt);
}

torch::Tensor ServedPolicy::act(const torch::Tensor& obs, const std::vector<std::optional<uint64_t>>& seeds,
                                at::Generator& gen) const {
  const int64_t B = obs.size(0), N = spec_.num_samples, D = spec_.noise_dim;
  auto noise = torch::empty({B, N, D});
  std::vector<int64_t> free_rows;
  for (int64_t i = 0; i < B; ++i) {
    if (seeds[size_t(i)]) {
      auto g = at::detail::createCPUGenerator(*seeds[size_t(i)]);
      noise[i].copy_(torch::randn({1, N, D}, g, torch::kFloat)[0]);
    } else {
      free_rows.push_back(i);
    }
  }
  if (!free_rows.empty()) {
    const auto z = torch::randn({int64_t(free_rows.size()), N, D}, gen, torch::kFloat);
    for (size_t k = 0; k < free_rows.size(); ++k) noise[free_rows[k]].copy_(z[int64_t(k)]);
  }
  torch::NoGradGuard no_grad;
  std::lock_guard<std::mutex> lock(mu_);
  return module_.forward({obs, noise}).toTensor();
}

}  // namespace otql::serve
