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

FlowValueModelImpl::FlowValueModelImpl(const AgentContext& ctx, const FlowConfig& flow_cfg, const CriticConfig& critic_cfg,
                                       const std::vector<int64_t>& value_hidden)
    : FlowCriticModelImpl(ctx, flow_cfg, critic_cfg) {
  MLPOptions mo;
  mo.in = ctx.obs_dim, mo.out = 1, mo.hidden = value_hidden, mo.layer_norm = true;  // value_layer_norm (qam)
  value = register_module("value", MLP(mo));
}

torch::Tensor FlowValueModelImpl::v(const torch::Tensor& s) { return value->forward(s).squeeze(1); }

}  // namespace otql
