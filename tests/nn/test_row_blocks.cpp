// Row-block parallelism (otql/row_blocks.h): the blocks give what one pass gives, the
// per-block gradients sum to the full backward pass, and repeated runs agree bit for bit.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <atomic>
#include <stdexcept>

#include "agents/otql.h"
#include "tests/agents/bandit.h"
#include "otql/core/machine.h"
#include "otql/nn/row_blocks.h"
#include "tests/nn/thread_count.h"

using namespace otql;
using otql::test::ThreadCount;

namespace {
torch::nn::Sequential small_net() {
  return torch::nn::Sequential(torch::nn::Linear(6, 32), torch::nn::GELU(), torch::nn::Linear(32, 3));
}
}  // namespace

TEST_CASE("row blocks on 2 threads match one pass, values and gradients", "[row_blocks]") {
  ThreadCount threads(2);
  torch::manual_seed(0);
  auto net = small_net();
  const int64_t n = 100;
  auto x = torch::randn({n, 6}), y = torch::randn({n, 3});
  auto f = [&](int64_t lo, int64_t hi) { return net->forward(x.slice(0, lo, hi)); };

  auto blocked = map_row_blocks(n, torch::kCPU, f);
  torch::Tensor whole;
  {
    torch::NoGradGuard g;
    whole = net->forward(x);
  }
  CHECK_FALSE(blocked.requires_grad());
  CHECK((blocked - whole).abs().max().item<float>() < 1e-6f);
  // Fewer rows than two blocks need: one pass, bit-identical.
  CHECK(torch::equal(map_row_blocks(n, torch::kCPU, f, /*min_rows=*/n), whole));

  // Loss mean((net(x) − y)²) as block shares; reference: one backward pass.
  auto share = [&](int64_t lo, int64_t hi) {
    auto d = net->forward(x.slice(0, lo, hi)) - y.slice(0, lo, hi);
    return BlockLoss{d.pow(2).sum() / double(n * 3), d.detach().sum()};
  };
  const auto params = net->parameters();
  auto r = row_block_gradients(n, torch::kCPU, params, share);
  auto again = row_block_gradients(n, torch::kCPU, params, share);
  auto loss = (net->forward(x) - y).pow(2).mean();
  loss.backward();
  CHECK(r.loss.item<double>() == Approx(loss.item<double>()).epsilon(1e-5));
  CHECK(r.stats.item<double>() == Approx((whole - y).sum().item<double>()).epsilon(1e-4));
  const auto summed = r.summed(), summed_again = again.summed();
  REQUIRE(summed.size() == params.size());
  for (size_t i = 0; i < params.size(); ++i) {
    REQUIRE(summed[i].defined());
    CHECK((summed[i] - params[i].grad()).abs().max().item<float>() < 1e-5f);
    CHECK(torch::equal(summed[i], summed_again[i]));  // summed in block order, not finish order
  }
  // set_gradients copies into the existing gradient (no aliasing of autograd's result).
  for (auto& p : params) p.mutable_grad().zero_();
  set_gradients(params, summed);
  for (size_t i = 0; i < params.size(); ++i) CHECK(torch::equal(params[i].grad(), summed[i]));
  summed[0].add_(1.0);
  CHECK_FALSE(torch::equal(params[0].grad(), summed[0]));
}

TEST_CASE("row blocks skip frozen parameters and rethrow a block's error", "[row_blocks]") {
  ThreadCount threads(2);
  torch::manual_seed(1);
  auto net = small_net();
  auto x = torch::randn({64, 6});
  const auto params = net->parameters();
  params[0].requires_grad_(false);
  auto r = row_block_gradients(64, torch::kCPU, params, [&](int64_t lo, int64_t hi) {
    return BlockLoss{net->forward(x.slice(0, lo, hi)).sum(), {}};
  });
  const auto summed = r.summed();
  CHECK_FALSE(summed[0].defined());
  CHECK(summed[1].defined());
  CHECK_FALSE(r.stats.defined());
  params[0].requires_grad_(true);
  CHECK_THROWS_WITH(map_row_blocks(64, torch::kCPU,
                                   [&](int64_t lo, int64_t) -> torch::Tensor {
                                     if (lo > 0) throw std::runtime_error("block failed");
                                     return x.slice(0, 0, 1);
                                   }),
                    Catch::Contains("block failed"));
}

TEST_CASE("an OTQL update on 2 threads matches the update on 1 thread", "[row_blocks][agents]") {
  // The same seed, batch and networks: the blocks change only the summation order.
  auto run = [](int threads_n) {
    ThreadCount threads(threads_n);
    torch::manual_seed(5);
    OTQLConfig cfg;
    cfg.flow.hidden = {64, 64};
    cfg.critic.hidden = {64, 64};
    cfg.num_samples = 4;
    cfg.num_value_samples = 3;
    OTQLAgent agent(cfg, testing::bandit_ctx());
    Metrics m;
    for (int k = 0; k < 3; ++k) m = agent.update(testing::bandit_batch(128));
    return m;
  };
  const auto one = run(1), two = run(2);
  REQUIRE(one.size() == two.size());
  for (size_t i = 0; i < one.size(); ++i) {
    INFO(one[i].first << ": " << one[i].second << " vs " << two[i].second);
    CHECK(one[i].first == two[i].first);
    CHECK(two[i].second == Approx(one[i].second).epsilon(1e-3).margin(1e-5));
  }
}

TEST_CASE("SerialThreads runs LibTorch's parallel ops on one thread and restores the count", "[row_blocks][machine]") {
  ThreadCount two(2);
  auto threads_used = [] {  // distinct OpenMP threads that ran a parallel_for's chunks
    std::atomic<int> mask{0};
    at::parallel_for(0, 1 << 16, 1, [&](int64_t, int64_t) { mask |= 1 << at::get_thread_num(); });
    return __builtin_popcount(unsigned(mask.load()));
  };
  REQUIRE(at::get_num_threads() == 2);
  {
    SerialThreads serial;
    CHECK(at::get_num_threads() == 1);
    CHECK(threads_used() == 1);
    {
      SerialThreads nested;  // already serial: nothing to change or restore
      CHECK(at::get_num_threads() == 1);
    }
    CHECK(at::get_num_threads() == 1);
  }
  CHECK(at::get_num_threads() == 2);
  // Inside a parallel region it leaves the setting alone.
  at::parallel_for(0, 2, 1, [&](int64_t, int64_t) { SerialThreads inner; });
  CHECK(at::get_num_threads() == 2);
  // couple() runs a batch's coupling under it: the same pairs on 2 threads as on 1, and the
  // count restored afterwards.
  auto z = torch::randn({64, 4}), a = torch::randn({64, 4}), c = torch::randn({64, 3}), adv = torch::randn({64});
  CouplingConfig cfg;
  cfg.kind = "wcot";
  auto pairs_at = [&](int n) {
    ThreadCount t(n);
    torch::manual_seed(7);
    return couple(cfg, {z, a, c, adv});
  };
  auto p1 = pairs_at(1), p2 = pairs_at(2);
  CHECK(torch::equal(p1.a_idx, p2.a_idx));
  CHECK(torch::equal(p1.z_idx, p2.z_idx));
  CHECK(at::get_num_threads() == 2);
}
