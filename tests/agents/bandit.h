// The one-step bandit shared by the agent tests: s = 0, a ~ U[−1, 1], r = −(a − 0.6)², the
// episode ends (no bootstrap), so the optimum is a* = 0.6 and BC of the data has E|a − a*| ≈ 0.58.
#pragma once

#include <torch/torch.h>

#include "agents/agent.h"

namespace otql::testing {

inline ChunkBatch bandit_batch(int64_t B) {
  ChunkBatch b;
  b.obs = torch::zeros({B, 1});
  b.next_obs = torch::zeros({B, 1});
  b.actions = torch::rand({B, 1}) * 2 - 1;
  b.reward = -(b.actions.squeeze(1) - 0.6).pow(2);
  b.discount = torch::full({B}, 0.99);
  b.bootstrap = torch::zeros({B});
  b.valid = torch::ones({B, 1});
  b.is_online = torch::zeros({B}, torch::kBool);
  return b;
}

inline AgentContext bandit_ctx() {
  AgentContext ctx;
  ctx.obs_dim = 1, ctx.act_dim = 1, ctx.horizon = 1;
  return ctx;
}

}  // namespace otql::testing
