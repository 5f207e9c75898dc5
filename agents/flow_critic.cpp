#include "agents/flow_critic.h"

namespace otql {

FlowCriticModelImpl::FlowCriticModelImpl(const AgentContext& ctx, const FlowConfig& flow_cfg,
                                         const CriticConfig& critic_cfg, const std::string& flow_name) {
  const int64_t D = ctx.horizon * ctx.act_dim;
  flow = register_module(flow_name, FlowPolicy(ctx, flow_cfg));
  critic = register_module("critic", CriticEnsemble(ctx.obs_dim, D, critic_cfg));
  target_critic = register_module("target_critic", CriticEnsemble(ctx.obs_dim, D, critic_cfg));
  hard_update(*target_critic, *critic);
}

}  // namespace otql
