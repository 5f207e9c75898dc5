// The one-step bandit shared by the agent tests: s = 0, a ~ U[−1, 1], r = −(a − 0.6)², the
// episode ends (no bootstrap), so the optimum is a* = 0.6 and BC of the data has E|a − a*| ≈ 0.58.
#pragma once

#include <torch/torch.h>

#include <sstream>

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

// Mean |a − 0.6| of the agent's actions after `steps` updates on batches of 256.
inline double bandit_error(Agent& agent, int steps) {
  for (int k = 0; k < steps; ++k) agent.update(bandit_batch(256));
  return (agent.act(torch::zeros({1000, 1})) - 0.6).abs().mean().item<double>();
}

inline AgentContext bandit_ctx() {
  AgentContext ctx;
  ctx.obs_dim = 1, ctx.act_dim = 1, ctx.horizon = 1;
  return ctx;
}

}  // namespace otql::testing

namespace otql::testing {

// Saves `a`'s model, loads it into `b` (a fresh agent of the same config) and returns whether
// both act alike on the given noise.
inline bool same_after_round_trip(Agent& a, Agent& b, const torch::Tensor& obs, const torch::Tensor& noise) {
  std::stringstream buf;
  torch::serialize::OutputArchive out;
  a.model().save(out);
  out.save_to(buf);
  torch::serialize::InputArchive in;
  in.load_from(buf);
  b.model().load(in);
  return torch::allclose(a.act_from_noise(obs, noise), b.act_from_noise(obs, noise));
}

}  // namespace otql::testing
