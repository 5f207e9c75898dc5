// The run's agent: built for a task (make_run_agent), copied for serving (copy_run_agent) and
// re-created from a run directory (load_run_agent); declared in train.h.
#include "otql/runner/train.h"

#include "otql/core/rng_guard.h"
#include "envs/manip/manip_env.h"

namespace otql {

std::unique_ptr<Agent> make_run_agent(const TrainConfig& cfg, const Env& env, AgentContext ctx,
                                      const AgentParams& params) {
  const auto& entry = find_agent(cfg.agent.name);
  if (cfg.vla.backbone.empty()) return entry.make(params, ctx);
  if (!cfg.observation.pixels())
    throw std::invalid_argument("vla.backbone: a VLA policy reads the cameras' frames: set obs_mode: pixels");
  const VLAExpect expect{cfg.observation.image_size, int64_t(cfg.observation.cameras.size()), ctx.obs_dim};
  auto backbone = std::make_shared<const VLABackbone>(cfg.vla.backbone, expect);
  if (ctx.obs_mean.empty()) ctx.obs_mean.assign(size_t(ctx.obs_dim), 0.f), ctx.obs_std.assign(size_t(ctx.obs_dim), 1.f);
  AgentContext features = ctx;  // the wrapped agent sees the backbone's (normalized) features
  features.obs_dim = vla_feature_dim(*backbone);
  features.obs_mean.assign(size_t(features.obs_dim), 0.f), features.obs_std.assign(size_t(features.obs_dim), 1.f);
  std::string instruction = cfg.vla.instruction;
  if (instruction.empty())
    if (const auto* me = dynamic_cast<const manip::ManipEnv*>(&env)) instruction = me->instruction();
  // flow_bc (SFT) never reads next_obs: the backbone skips the successor frames there.
  return std::make_unique<VLAAgent>(entry.make(params, features), backbone, ctx, cfg.vla, instruction,
                                    cfg.agent.name != "flow_bc");
}

std::unique_ptr<Agent> copy_run_agent(const TrainConfig& cfg, Agent& agent) {
  KeepCpuRng keep;
  const auto env = make_task(cfg.task);
  AgentContext ctx;
  ctx.obs_dim = env->observation_space().dim, ctx.act_dim = env->action_space().dim;
  ctx.horizon = cfg.runner.horizon, ctx.gamma = cfg.runner.gamma, ctx.device = torch::kCPU;
  auto copy = make_run_agent(cfg, *env, ctx, *cfg.agent.params);  // statistics come with the buffers below
  torch::NoGradGuard no_grad;
  auto& from = agent.model();
  auto& to = copy->model();
  const auto params = from.named_parameters(true), buffers = from.named_buffers(true);
  for (auto& kv : to.named_parameters(true)) {
    const auto* src = params.find(kv.key());
    if (!src) throw std::logic_error("copy_run_agent: parameter " + kv.key() + " missing in the source");
    kv.value().copy_(*src);
  }
  for (auto& kv : to.named_buffers(true)) {
    const auto* src = buffers.find(kv.key());
    if (!src) throw std::logic_error("copy_run_agent: buffer " + kv.key() + " missing in the source");
    if (kv.value().sizes() != src->sizes()) kv.value().resize_(src->sizes());
    kv.value().copy_(*src);
  }
  return copy;
}

std::unique_ptr<Agent> load_run_agent(const std::string& run_dir, const std::string& checkpoint, TrainConfig& cfg,
                                      const torch::Device& device, const std::vector<std::string>& overrides,
                                      int64_t* step) {
  const std::string file = run_dir + "/config.yaml";
  cfg = load_run_config<TrainConfig>(file, overrides);
  apply_run_file_defaults(cfg, file);
  register_custom_maze(cfg.maze, file);
  auto env = make_task(cfg.task);
  AgentContext ctx;
  ctx.obs_dim = env->observation_space().dim, ctx.act_dim = env->action_space().dim;
  ctx.horizon = cfg.runner.horizon, ctx.gamma = cfg.runner.gamma, ctx.device = device;
  auto agent = make_run_agent(cfg, *env, ctx, *cfg.agent.params);  // statistics come from the checkpoint
  TrainState state;
  load_checkpoint(checkpoint.empty() ? last_checkpoint(run_dir) : checkpoint, *agent, step ? &state : nullptr, nullptr,
                  nullptr, device);
  if (step) *step = state.step;
  return agent;
}

}  // namespace otql
