#include "otql/serve/policy.h"

#include <ATen/CPUGeneratorImpl.h>

#include <filesystem>
#include <sstream>

#include "agents/vla.h"
#include "envs/registry.h"
#include "otql/core/files.h"
#include "otql/runner/export_policy.h"
#include "otql/runner/train.h"

namespace otql::serve {

ServedPolicy::ServedPolicy(const std::string& torchscript, uint64_t version, std::string source)
    : version_(version), backend_("torchscript") {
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
  if (spec_.state_dim < 1 || spec_.action_dim < 1 || spec_.horizon < 1 || spec_.num_samples < 1 ||
      spec_.noise_dim != spec_.horizon * spec_.action_dim)
    throw std::invalid_argument(source + ": not an otql policy (obs_dim " + std::to_string(spec_.state_dim) + ", act_dim " +
                                std::to_string(spec_.action_dim) + ", horizon " + std::to_string(spec_.horizon) +
                                ", noise_dim " + std::to_string(spec_.noise_dim) + " do not fit together)");
  spec_.action_low.assign(size_t(spec_.action_dim), -1.f), spec_.action_high.assign(size_t(spec_.action_dim), 1.f);
  try {  // the task's control rate and bounds where this build knows the task (a custom maze it may not)
    const auto env = make_task(spec_.task);
    spec_.control_hz = env->control_hz();
    if (env->action_space().dim == spec_.action_dim) set_bounds(*env);
  } catch (const std::exception&) {
  }
  spec_.source = std::move(source);
  probe();
}

ServedPolicy::ServedPolicy(std::unique_ptr<Agent> agent, const TrainConfig& cfg, uint64_t version, std::string source)
    : agent_(std::move(agent)), version_(version), backend_("agent") {
  const auto env = make_task(cfg.task);
  spec_.state_dim = env->observation_space().dim;
  spec_.action_dim = env->action_space().dim;
  spec_.horizon = cfg.runner.horizon;
  spec_.noise_dim = spec_.horizon * spec_.action_dim;
  auto* vla = dynamic_cast<VLAAgent*>(agent_.get());
  const ActPath path = vla ? vla->inner().act_path() : agent_->act_path();
  spec_.num_samples = path.kind.empty() ? 1 : path.num_samples;
  if (vla) {  // frames of the run's cameras, and an instruction (the run's own when none is sent)
    for (const auto& c : cfg.observation.cameras)
      spec_.cameras.push_back({c, cfg.observation.image_size, cfg.observation.image_size, 3});
    spec_.instruction = true;
  }
  spec_.control_hz = env->control_hz();
  set_bounds(*env);
  spec_.task = cfg.task, spec_.agent = cfg.agent.name, spec_.source = std::move(source);
  probe();
}

void ServedPolicy::set_bounds(const Env& env) {
  const auto& box = env.action_space();
  spec_.action_low.assign(box.low.begin(), box.low.end());
  spec_.action_high.assign(box.high.begin(), box.high.end());
}

// One forward pass on zeros before anything is served: a policy that cannot be driven from
// given noise, or whose output is not [1, horizon, action_dim] finite floats, is refused here
// (std::invalid_argument naming its source: exit 2) rather than at the first request.
void ServedPolicy::probe() {
  // The bounds as tensors once (checked() compares every batch's output with them).
  low_ = torch::tensor(spec_.action_low), high_ = torch::tensor(spec_.action_high);
  int64_t bytes = 0;
  for (const auto& c : spec_.cameras) bytes += c.height * c.width * c.channels;
  try {
    checked(forward(torch::zeros({1, spec_.state_dim}), bytes ? torch::zeros({1, bytes}, torch::kUInt8) : torch::Tensor(),
                    torch::Tensor(), torch::zeros({1, spec_.num_samples, spec_.noise_dim})),
            1);
  } catch (const std::exception& e) {
    const std::string msg = dynamic_cast<const c10::Error*>(&e) ? static_cast<const c10::Error&>(e).what_without_backtrace() : e.what();
    throw std::invalid_argument(spec_.source + ": " + spec_.agent + " policy cannot be served: " + msg);
  }
}

torch::Tensor ServedPolicy::checked(const torch::Tensor& out, int64_t B) const {
  const std::vector<int64_t> want{B, spec_.horizon, spec_.action_dim};
  if (!out.defined() || out.sizes().vec() != want)
    throw PolicyFailure("the policy returned " + (out.defined() ? "shape " + c10::str(out.sizes()) : std::string("nothing")) +
                        ", not [" + std::to_string(B) + ", " + std::to_string(spec_.horizon) + ", " +
                        std::to_string(spec_.action_dim) + "] (batch, horizon, action_dim)");
  if (!out.is_floating_point()) throw PolicyFailure("the policy returned " + std::string(c10::toString(out.scalar_type())) + ", not floats");
  auto a = out.to(torch::kFloat).contiguous();
  if (!torch::isfinite(a).all().item<bool>()) throw PolicyFailure("the policy's output is not finite (NaN or Inf)");
  // Clipped to the action bounds, counted: a robot never gets an action outside them.
  const auto outside = (a < low_) | (a > high_);
  if (const int64_t n = outside.sum().item<int64_t>(); n > 0) {
    clipped_ += n;
    a = torch::max(torch::min(a, high_), low_);
  }
  return a;
}

ServedPolicy::~ServedPolicy() = default;

std::shared_ptr<const ServedPolicy> ServedPolicy::from_file(const std::string& path, uint64_t version) {
  require_regular_file(path, "--policy");
  return std::make_shared<const ServedPolicy>(read_file(path), version, path);
}

std::shared_ptr<const ServedPolicy> ServedPolicy::from_run(const std::string& run_dir, const std::string& checkpoint,
                                                           uint64_t version, const std::string& backend) {
  if (backend != "auto" && backend != "agent" && backend != "torchscript")
    throw std::invalid_argument("serve.backend: '" + backend + "': one of auto, agent, torchscript");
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
  if (backend != "torchscript") return std::make_shared<const ServedPolicy>(std::move(agent), cfg, version, ckpt);
  const auto bytes = export_agent_bytes(*agent, cfg, std::filesystem::path(ckpt).filename().string());
  return std::make_shared<const ServedPolicy>(bytes, version, ckpt);
}

torch::Tensor ServedPolicy::encode_instruction(const std::string& text) const {
  const auto* vla = dynamic_cast<const VLAAgent*>(agent_.get());
  return vla ? vla->encode_instructions({text}) : torch::Tensor();
}

torch::Tensor ServedPolicy::forward(const torch::Tensor& obs, const torch::Tensor& images, const torch::Tensor& words,
                                    const torch::Tensor& noise) const {
  torch::NoGradGuard no_grad;
  std::lock_guard<std::mutex> lock(mu_);
  const int64_t B = obs.size(0);
  if (!agent_) return module_.forward({obs, noise}).toTensor();
  if (auto* vla = dynamic_cast<VLAAgent*>(agent_.get())) {
    const auto w = words.defined() ? words : vla->encode_instructions(std::vector<std::string>(size_t(B)));
    return vla->act_with_images_from_noise(obs, images, noise, w).view({B, spec_.horizon, spec_.action_dim});
  }
  return agent_->act_from_noise(obs, noise).view({B, spec_.horizon, spec_.action_dim});
}

torch::Tensor ServedPolicy::act(const torch::Tensor& obs, const torch::Tensor& images, const torch::Tensor& words,
                                const std::vector<std::optional<uint64_t>>& seeds, at::Generator& gen) const {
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
  return checked(forward(obs, images, words, noise), B);
}

}  // namespace otql::serve
