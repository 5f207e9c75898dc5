// The fused inference forward against LibTorch's: same candidates, same choice, same chunks.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/actor_critic.h"
#include "otql/fast_forward.h"

using namespace otql;

namespace {
void check_same(const FlowConfig& fc, const CriticConfig& cc, int64_t B, int64_t n) {
  AgentContext ctx;
  ctx.obs_dim = 3, ctx.act_dim = 2, ctx.horizon = 4;
  torch::manual_seed(11);
  FlowPolicy policy(ctx, fc);
  CriticEnsemble critic(3, 8, cc);
  // Non-trivial biases and LayerNorm affines (they start at 0 and 1).
  {
    torch::NoGradGuard g;
    for (auto& p : policy->parameters()) p.add_(torch::randn_like(p) * 0.1);
    for (auto& p : critic->parameters()) p.add_(torch::randn_like(p) * 0.1);
  }
  auto c = torch::randn({B, 3});
  torch::manual_seed(5);
  auto ref = best_of_n(policy, critic, c, n, fc.nfe);
  FastBestOfN fast(*policy->field, fc.activation, *critic, cc.activation, cc.layer_norm, fc.nfe, fc.clip, fc.clip_value);
  torch::manual_seed(5);
  auto got = fast.sample(c, n);
  INFO("max |fast - torch| = " << (got - ref).abs().max().item<float>());
  CHECK(torch::allclose(got, ref, 1e-4, 1e-5));
}
}  // namespace

TEST_CASE("the fused best-of-N sampler matches the LibTorch path", "[fast]") {
  FlowConfig fc;
  fc.hidden = {32, 32}, fc.nfe = 3, fc.clip = true;
  CriticConfig cc;
  cc.hidden = {32, 32}, cc.num_critics = 2;
  check_same(fc, cc, 2, 5);  // 10 rows: the 4-row blocks and the remainder
  check_same(fc, cc, 1, 1);  // no ranking
  fc.layer_norm = true, fc.time_features = "raw", fc.activation = "silu";
  cc.layer_norm = false, cc.activation = "relu";
  check_same(fc, cc, 3, 4);
}
