// The agent registry (plain data, one entry per agent file pair) and the shared pieces of
// agents/agent.h.
#include <stdexcept>

#include "agents/agent.h"
#include "agents/catalog.h"
#include "agents/cgql.h"
#include "agents/dsrl.h"
#include "agents/ewfm.h"
#include "agents/fawac.h"
#include "agents/fedit.h"
#include "agents/flow_bc.h"
#include "agents/fql.h"
#include "agents/ifql.h"
#include "agents/otql.h"
#include "agents/qam.h"
#include "agents/qc.h"
#include "agents/qsm.h"
#include "agents/rebrac.h"
#include "agents/sac.h"

namespace otql {

namespace {
template <class Cfg, class A>
AgentEntry entry(const std::string& name, const std::string& description) {
  return {name, description, [] { return std::make_shared<AgentParamsOf<Cfg>>(); },
          [](const AgentParams& p, const AgentContext& ctx) -> std::unique_ptr<Agent> {
            return std::make_unique<A>(dynamic_cast<const AgentParamsOf<Cfg>&>(p).cfg, ctx);
          }};
}
}  // namespace

const std::vector<AgentEntry>& registered_agents() {
  static const std::vector<AgentEntry> agents{
      entry<FlowBCConfig, FlowBCAgent>("flow_bc", "conditional flow matching on action chunks (the base flow)"),
      entry<OTQLConfig, OTQLAgent>("otql", "optimal-transport Q-learning: wCOT-weighted CFM + critic ensemble"),
      entry<FQLConfig, FQLAgent>("fql", "flow Q-learning: BC flow distilled into a one-step policy that maximizes Q"),
      entry<QCConfig, QCAgent>("qc", "Q-chunking: BC flow, best-of-N chunks ranked by the critic"),
      entry<EWFMConfig, EWFMAgent>("ewfm", "energy-weighted flow matching: e^(lambda A)-weighted CFM, independent coupling"),
      entry<QAMConfig, QAMAgent>("qam", "Q-learning with adjoint matching: a fine flow tilted by the critic's gradient through the base flow's memoryless SDE (qam)"),
      entry<QAMFQLConfig, QAMAgent>("qam_fql", "QAM-F: QAM plus a one-step policy distilled from its fine flow while maximizing Q (qam QAM_FQL)"),
      entry<QAMEditConfig, QAMAgent>("qam_edit", "QAM-E: QAM plus an EXPO edit policy on the fine flow's samples (qam QAM_EDIT)"),
      entry<IFQLConfig, IFQLAgent>("ifql", "implicit flow Q-learning: expectile value, BC flow, best-of-N by the heads' minimum (qam)"),
      entry<FAWACConfig, FAWACAgent>("fawac", "advantage-weighted flow matching: exp(inv_temp (Q - V))-weighted CFM, learned V (qam)"),
      entry<FEditConfig, FEditAgent>("fedit", "flow + edit policy (EXPO): a BC flow's samples refined by a tanh-Gaussian edit that maximizes Q (qam)"),
      entry<CGQLConfig, CGQLAgent>("cgql", "classifier-guidance Q-learning: BC flow sampled with the critic's action gradient added to its velocity (qam, simple mode)"),
      entry<QSMConfig, QSMAgent>("qsm", "Q-score matching: a DDPM actor whose noise prediction matches -inv_temp grad Q, plus BC (qam dcgql)"),
      entry<DACConfig, QSMAgent>("dac", "diffusion actor-critic: the DDPM actor's prediction weighted by grad Q, plus BC, clipped sampler (qam dcgql)"),
      entry<ReBRACConfig, ReBRACAgent>("rebrac", "ReBRAC: deterministic tanh actor, Q-normalized actor loss + BC, noisy target actions (qam)"),
      entry<SACConfig, SACAgent>("sac", "soft actor-critic: tanh-Gaussian actor, twin critics (min), entropy auto-tuning (OGBench's expert trainer)"),
      entry<DSRLConfig, DSRLAgent>("dsrl", "noise-space steering of a BC flow decoded through its EMA (qam DSRL; base_mode frozen: DSRL-NA)"),
  };
  return agents;
}

ObsNormalizerImpl::ObsNormalizerImpl(const AgentContext& ctx) {
  auto m = ctx.obs_mean.empty() ? torch::zeros({ctx.obs_dim}) : torch::tensor(ctx.obs_mean);
  auto s = ctx.obs_std.empty() ? torch::ones({ctx.obs_dim}) : torch::tensor(ctx.obs_std);
  mean_ = register_buffer("mean", m.reshape({1, ctx.obs_dim}));
  std_ = register_buffer("std", s.reshape({1, ctx.obs_dim}));
}

torch::Tensor noise_rows(const torch::Tensor& obs, const torch::Tensor& noise, int64_t n, int64_t d) {
  TORCH_CHECK(noise.dim() == 3 && noise.size(0) == obs.size(0) && noise.size(1) == n && noise.size(2) == d,
              "act_from_noise: noise of shape [", obs.size(0), ", ", n, ", ", d, "] expected, got ", noise.sizes());
  return noise.reshape({obs.size(0) * n, d});
}

std::vector<std::pair<std::string, std::string>> agent_catalog() {
  std::vector<std::pair<std::string, std::string>> out;
  for (const auto& a : registered_agents()) out.emplace_back(a.name, a.description);
  return out;
}

std::vector<std::string> agent_names() {
  std::vector<std::string> out;
  for (const auto& a : registered_agents()) out.push_back(a.name);
  return out;
}

const AgentEntry& find_agent(const std::string& name) {
  for (const auto& a : registered_agents())
    if (a.name == name) return a;
  std::string known;
  for (const auto& a : registered_agents()) known += (known.empty() ? "" : ", ") + a.name;
  throw std::invalid_argument("unknown agent '" + name + "' (known: " + known + ")");
}

}  // namespace otql
