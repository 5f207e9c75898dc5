// Agents on hand-built batches: the registry, and a one-step bandit with a known optimum.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/agent.h"
#include "agents/flow_bc.h"
#include "agents/otql.h"
#include "tests/agents/bandit.h"

using namespace otql;

using testing::bandit_batch;
using testing::bandit_ctx;

TEST_CASE("agents are created by name, and unknown names list the known ones", "[agents]") {
  CHECK(agent_names() == std::vector<std::string>{"flow_bc", "otql", "fql", "qc", "ewfm", "qam", "qam_fql", "qam_edit", "ifql", "fawac", "fedit", "cgql", "qsm", "dac", "rebrac", "sac", "dsrl"});
  CHECK_THROWS_WITH(find_agent("td3"), Catch::Contains("known: flow_bc, otql, fql, qc, ewfm, qam, qam_fql, qam_edit, ifql, fawac, fedit, cgql, qsm, dac, rebrac, sac, dsrl"));
  auto params = find_agent("otql").make_params();
  auto agent = find_agent("otql").make(*params, bandit_ctx());
  auto a = agent->act(torch::zeros({3, 1}));
  CHECK(a.sizes() == torch::IntArrayRef({3, 1}));
  CHECK(a.abs().max().item<float>() <= 1.0f);
}

TEST_CASE("OTQL moves the policy toward the bandit optimum and its TD error falls", "[agents]") {
  torch::manual_seed(3);
  OTQLConfig cfg;
  cfg.flow.hidden = {64, 64};
  cfg.critic.hidden = {64, 64};
  cfg.coupling.lambda = 10.0;
  cfg.num_samples = 1;  // measure the flow itself, not best-of-N
  cfg.actor_lr = 1e-3, cfg.critic_lr = 1e-3;
  OTQLAgent otql(cfg, bandit_ctx());
  FlowBCConfig bc_cfg;
  bc_cfg.flow.hidden = {64, 64};
  bc_cfg.lr = 1e-3;
  FlowBCAgent bc(bc_cfg, bandit_ctx());
  double first_td = 0, last_td = 0;
  const int steps = 600;
  for (int k = 0; k < steps; ++k) {
    auto batch = bandit_batch(256);
    const auto m = otql.update(batch);
    bc.update(batch);
    REQUIRE(m[0].first == "critic_loss");
    if (k < 50) first_td += m[0].second / 50;
    if (k >= steps - 50) last_td += m[0].second / 50;
  }
  torch::manual_seed(4);
  const double otql_err = (otql.act(torch::zeros({2000, 1})) - 0.6).abs().mean().item<double>();
  const double bc_err = (bc.act(torch::zeros({2000, 1})) - 0.6).abs().mean().item<double>();
  INFO("TD " << first_td << " -> " << last_td << "; |a − 0.6|: otql " << otql_err << ", bc " << bc_err);
  CHECK(last_td < 0.5 * first_td);
  CHECK(otql_err < 0.6 * bc_err);  // BC of U[−1,1] has E|a − 0.6| ≈ 0.58
}
