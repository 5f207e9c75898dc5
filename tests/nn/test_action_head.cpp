// The SmolVLA-style action head (otql/action_head.h): causal structure, the frozen backbone
// (none or TorchScript) and its errors, training through flow_bc, OTQL on top, save/load.
#include <catch2/catch.hpp>
#include <torch/script.h>
#include <torch/torch.h>

#include <filesystem>
#include <fstream>

#include "agents/flow_bc.h"
#include "agents/otql.h"
#include "otql/nn/action_head.h"

using namespace otql;
namespace fs = std::filesystem;

namespace {
ActionHeadConfig small_head() {
  ActionHeadConfig c;
  c.d_model = 32, c.heads = 4, c.layers = 2;
  return c;
}

std::string head_tmp(const std::string& name) {
  const auto dir = fs::temp_directory_path() / "otql_action_head_test";
  fs::create_directories(dir);
  return (dir / name).string();
}

// A TorchScript backbone written from C++: obs [B, 4] → tokens [B, 2, 3] (or a bad shape).
std::string write_backbone(const std::string& name, const std::string& body) {
  torch::jit::Module m("Backbone");
  m.register_parameter("w", torch::randn({4, 6}), false);
  m.define("def forward(self, x):\n    " + body + "\n");
  const auto path = head_tmp(name);
  m.save(path);
  return path;
}
}  // namespace

TEST_CASE("action head: causal self-attention, shapes, time and condition dependence", "[action_head]") {
  torch::manual_seed(0);
  const int64_t H = 4, da = 2, B = 3;
  auto cfg = small_head();
  ActionHead head(H, da, 6, cfg);
  auto t = torch::rand({B}), x = torch::randn({B, H * da}), c = torch::randn({B, 6});
  auto v = head->forward(t, x, c);
  REQUIRE(v.sizes() == torch::IntArrayRef({B, H * da}));
  // Changing the last step's action leaves the earlier steps' velocities exactly as they were.
  auto x2 = x.clone();
  x2.slice(1, (H - 1) * da, H * da).add_(1.0);
  auto v2 = head->forward(t, x2, c);
  CHECK(torch::equal(v.slice(1, 0, (H - 1) * da), v2.slice(1, 0, (H - 1) * da)));
  CHECK_FALSE(torch::equal(v.slice(1, (H - 1) * da, H * da), v2.slice(1, (H - 1) * da, H * da)));
  // Not causal: every step sees every other.
  cfg.causal = false;
  torch::manual_seed(0);
  ActionHead open(H, da, 6, cfg);
  CHECK_FALSE(torch::equal(open->forward(t, x, c).slice(1, 0, da), open->forward(t, x2, c).slice(1, 0, da)));
  // Time and condition both matter.
  CHECK_FALSE(torch::allclose(head->forward(t + 0.3, x, c), v));
  CHECK_FALSE(torch::allclose(head->forward(t, x, c + 1.0), v));
  CHECK(head->macs_per_sample() > 0);
}

TEST_CASE("action head: backbone none splits the observation, errors name the key", "[action_head]") {
  auto cfg = small_head();
  cfg.prefix_tokens = 3;
  ActionHead head(2, 1, 6, cfg);
  CHECK(head->backbone().tokens() == 3);
  CHECK(head->backbone().token_dim() == 2);
  cfg.prefix_tokens = 4;
  CHECK_THROWS_WITH(ActionHead(2, 1, 6, cfg), Catch::Contains("agent.flow.head.prefix_tokens") &&
                                                  Catch::Contains("does not divide the observation size 6"));
  cfg = small_head();
  cfg.heads = 5;
  CHECK_THROWS_WITH(ActionHead(2, 1, 6, cfg), Catch::Contains("agent.flow.head.heads"));
}

TEST_CASE("action head: a TorchScript backbone is frozen, not saved, and checked", "[action_head]") {
  torch::manual_seed(1);
  auto cfg = small_head();
  cfg.backbone = write_backbone("good.pt", "return torch.matmul(x, self.w).view(x.size(0), 2, 3)");
  ActionHead head(3, 2, 4, cfg);
  CHECK(head->backbone().tokens() == 2);
  CHECK(head->backbone().token_dim() == 3);
  for (const auto& p : head->named_parameters()) CHECK(p.key().find("w") != 0);  // the backbone is not a parameter
  auto t = torch::rand({5}), x = torch::randn({5, 6}).requires_grad_(), obs = torch::randn({5, 4});
  auto before = head->backbone().forward(obs);
  CHECK_FALSE(before.requires_grad());
  // A training step moves the head, never the backbone.
  torch::optim::Adam opt(head->parameters(), torch::optim::AdamOptions(1e-2));
  head->forward(t, x, obs).pow(2).mean().backward();
  CHECK(x.grad().abs().sum().item<float>() > 0);
  opt.step();
  CHECK(torch::equal(head->backbone().forward(obs), before));

  cfg.backbone = head_tmp("missing.pt");
  CHECK_THROWS_WITH(ActionHead(3, 2, 4, cfg), Catch::Contains("agent.flow.head.backbone: " + cfg.backbone) &&
                                                  Catch::Contains("cannot open"));
  cfg.backbone = head_tmp("garbage.pt");
  std::ofstream(cfg.backbone) << "not a model";
  CHECK_THROWS_WITH(ActionHead(3, 2, 4, cfg), Catch::Contains("not a TorchScript module"));
  cfg.backbone = write_backbone("flat.pt", "return torch.matmul(x, self.w).view(-1)");
  CHECK_THROWS_WITH(ActionHead(3, 2, 4, cfg), Catch::Contains("expected [B, T, d] or [B, d]"));
  cfg.backbone = write_backbone("wrong_in.pt", "return torch.matmul(x, self.w)");
  CHECK_THROWS_WITH(ActionHead(3, 2, 5, cfg), Catch::Contains("fails on an observation of size 5"));
}

TEST_CASE("flow_bc trains an action head on a conditional chunk task; checkpoints round-trip", "[action_head]") {
  // Chunk (H = 2, one action each) = (s, −s) for s ~ U[−1, 1]: a conditional target.
  torch::manual_seed(2);
  AgentContext ctx;
  ctx.obs_dim = 1, ctx.act_dim = 1, ctx.horizon = 2;
  FlowBCConfig cfg;
  cfg.flow.architecture = "action_head";
  cfg.flow.head = small_head();
  cfg.flow.nfe = 4;
  cfg.lr = 3e-3;
  FlowBCAgent agent(cfg, ctx);
  auto batch = [](int64_t B) {
    ChunkBatch b;
    b.obs = torch::rand({B, 1}) * 2 - 1;
    b.actions = torch::cat({b.obs, -b.obs}, 1);
    b.valid = torch::ones({B, 2});
    return b;
  };
  double first = 0, last = 0;
  for (int k = 0; k < 400; ++k) {
    const auto m = agent.update(batch(128));
    if (k < 20) first += m[0].second / 20;
    if (k >= 380) last += m[0].second / 20;
  }
  auto s = torch::linspace(-0.9, 0.9, 64).unsqueeze(1);
  auto a = agent.act(s);
  const double err = (a - torch::cat({s, -s}, 1)).abs().mean().item<double>();
  INFO("CFM loss " << first << " -> " << last << ", mean |a - target| " << err);
  CHECK(last < 0.5 * first);
  CHECK(err < 0.15);  // the unconditional spread of the data would give ≈ 0.5

  // The policy saves and reloads (the head's parameters and buffers; no backbone file here).
  const auto path = head_tmp("policy.pt");
  {
    torch::serialize::OutputArchive out;
    agent.model().save(out);
    out.save_to(path);
  }
  FlowPolicy reloaded(ctx, cfg.flow);
  load_base_flow(reloaded, path);
  auto z = torch::randn({64, 2});
  torch::NoGradGuard g;
  auto& policy = dynamic_cast<FlowPolicyImpl&>(agent.model());
  CHECK(torch::equal(reloaded->integrate(z, s, 4), policy.integrate(z, s, 4)));
}

TEST_CASE("OTQL post-trains an action-head flow (LibTorch path at inference)", "[action_head][agents]") {
  torch::manual_seed(3);
  AgentContext ctx;
  ctx.obs_dim = 2, ctx.act_dim = 1, ctx.horizon = 2;
  OTQLConfig cfg;
  cfg.flow.architecture = "action_head";
  cfg.flow.head = small_head();
  cfg.critic.hidden = {32, 32};
  OTQLAgent agent(cfg, ctx);
  ChunkBatch b;
  b.obs = torch::randn({64, 2});
  b.next_obs = torch::randn({64, 2});
  b.actions = torch::rand({64, 2}) * 2 - 1;
  b.reward = torch::randn({64});
  b.discount = torch::full({64}, 0.99);
  b.bootstrap = torch::ones({64});
  b.valid = torch::ones({64, 2});
  b.is_online = torch::zeros({64}, torch::kBool);
  const auto m = agent.update(b);
  for (const auto& kv : m) CHECK(std::isfinite(kv.second));
  auto a = agent.act(torch::randn({3, 2}));
  CHECK(a.sizes() == torch::IntArrayRef({3, 2}));
  CHECK(a.abs().max().item<float>() <= 1.0f);
  double macs = 0;
  for (const auto& kv : agent.update_macs(64)) macs += kv.second;
  CHECK(macs > 0);
}
