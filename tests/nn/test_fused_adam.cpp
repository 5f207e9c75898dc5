// The fused Adam step (otql/nn/fused_adam.h) against torch::optim::Adam on the same gradients:
// same parameters and moments to float rounding over several steps, the optimizer's own state
// (so the two can alternate, as after a checkpoint), bitwise the same on 1 and 2 threads, and
// nothing changed where it does not apply.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include <sstream>
#include <string>
#include <type_traits>

#include "otql/nn/fused_adam.h"
#include "otql/nn/row_blocks.h"
#include "tests/nn/thread_count.h"

using namespace otql;

namespace {
// Shapes with tails (not multiples of 16) and one smaller than a group.
std::vector<torch::Tensor> make_params(uint64_t seed) {
  torch::manual_seed(seed);
  std::vector<torch::Tensor> ps;
  for (auto shape : std::vector<std::vector<int64_t>>{{37, 5}, {256, 33}, {7}, {1}})
    ps.push_back(torch::randn(shape).requires_grad_(true));
  return ps;
}

std::vector<torch::Tensor> clone_params(const std::vector<torch::Tensor>& ps) {
  std::vector<torch::Tensor> out;
  for (const auto& p : ps) out.push_back(p.detach().clone().requires_grad_(true));
  return out;
}

// parts[b][i] for step t: gradients of very different sizes per tensor, as a network gives.
std::vector<std::vector<torch::Tensor>> make_parts(const std::vector<torch::Tensor>& ps, int blocks, int t) {
  torch::manual_seed(1000 + uint64_t(t));
  std::vector<std::vector<torch::Tensor>> parts(static_cast<size_t>(blocks));
  for (auto& part : parts)
    for (size_t i = 0; i < ps.size(); ++i) part.push_back(torch::randn(ps[i].sizes()) * std::pow(10.0, double(i) - 2));
  return parts;
}

// The reference: the parts summed in block order, then LibTorch's own step.
void reference_step(torch::optim::Adam& opt, const std::vector<torch::Tensor>& ps,
                    const std::vector<std::vector<torch::Tensor>>& parts) {
  std::vector<torch::Tensor> sum(ps.size());
  for (const auto& part : parts)
    for (size_t i = 0; i < ps.size(); ++i) sum[i] = sum[i].defined() ? sum[i] + part[i] : part[i].clone();
  apply_gradients(opt, ps, sum);
}

float max_diff(const torch::Tensor& a, const torch::Tensor& b) { return (a - b).abs().max().item<float>(); }

// The optimizer's state of one parameter, under the key LibTorch uses (the TensorImpl's
// address: as a string in 1.13, the pointer in 2.x).
template <class Map>
typename Map::key_type key_of(const Map&, const torch::Tensor& p) {
  using Key = typename Map::key_type;
  if constexpr (std::is_same_v<Key, std::string>) {
    std::ostringstream key;
    key << p.unsafeGetTensorImpl();
    return key.str();
  } else {
    return static_cast<Key>(p.unsafeGetTensorImpl());
  }
}

torch::optim::AdamParamState& adam_state(torch::optim::Adam& opt, const torch::Tensor& p) {
  return static_cast<torch::optim::AdamParamState&>(*opt.state().at(key_of(opt.state(), p)));
}
}  // namespace

TEST_CASE("fused Adam follows torch::optim::Adam step by step", "[fused_adam]") {
  for (int blocks : {1, 2, 3}) {
    auto fused = make_params(7), ref = clone_params(fused);
    auto options = torch::optim::AdamOptions(3e-4).betas({0.9, 0.999}).eps(1e-8);
    torch::optim::Adam opt_fused(fused, options), opt_ref(ref, options);
    for (int t = 0; t < 6; ++t) {
      const auto parts = make_parts(fused, blocks, t);
      {
        torch::NoGradGuard g;
        REQUIRE(fused_adam_step(opt_fused, fused, parts));
      }
      reference_step(opt_ref, ref, parts);
    }
    for (size_t i = 0; i < fused.size(); ++i) {
      INFO("blocks " << blocks << ", parameter " << i);
      const float scale = 1 + ref[i].abs().max().item<float>();
      CHECK(max_diff(fused[i], ref[i]) < 2e-6f * scale);
      CHECK(max_diff(fused[i].grad(), ref[i].grad()) <= 1e-6f * (1 + ref[i].grad().abs().max().item<float>()));
      auto &sf = adam_state(opt_fused, fused[i]), &sr = adam_state(opt_ref, ref[i]);
      CHECK(sf.step() == 6);
      CHECK(sr.step() == 6);
      CHECK(max_diff(sf.exp_avg(), sr.exp_avg()) <= 1e-6f * (1 + sr.exp_avg().abs().max().item<float>()));
      CHECK(max_diff(sf.exp_avg_sq(), sr.exp_avg_sq()) <= 1e-6f * (1 + sr.exp_avg_sq().abs().max().item<float>()));
    }
    // The parameters did move (the test could not pass on a no-op).
    CHECK(max_diff(fused[1], make_params(7)[1]) > 1e-4f);
  }
}

TEST_CASE("fused Adam and LibTorch's step share the optimizer state", "[fused_adam]") {
  // fused, generic, fused, ... against generic only: the state the one leaves is the other's.
  auto mixed = make_params(3), ref = clone_params(mixed);
  torch::optim::Adam opt_mixed(mixed, torch::optim::AdamOptions(1e-3)), opt_ref(ref, torch::optim::AdamOptions(1e-3));
  for (int t = 0; t < 6; ++t) {
    const auto parts = make_parts(mixed, 2, t);
    if (t % 2 == 0) {
      torch::NoGradGuard g;
      REQUIRE(fused_adam_step(opt_mixed, mixed, parts));
    } else {
      reference_step(opt_mixed, mixed, parts);
    }
    reference_step(opt_ref, ref, parts);
  }
  for (size_t i = 0; i < mixed.size(); ++i) {
    CHECK(adam_state(opt_mixed, mixed[i]).step() == 6);
    CHECK(max_diff(mixed[i], ref[i]) < 2e-6f * (1 + ref[i].abs().max().item<float>()));
  }
}

TEST_CASE("fused Adam gives the same bits on 1 and 2 threads", "[fused_adam]") {
  // A tensor large enough for at::parallel_for to split it (> 1024 groups), with a tail.
  auto run = [](int threads) {
    otql::test::ThreadCount tc(threads);
    torch::manual_seed(5);
    std::vector<torch::Tensor> ps{torch::randn({300, 71}).requires_grad_(true), torch::randn({13}).requires_grad_(true)};
    torch::optim::Adam opt(ps, torch::optim::AdamOptions(1e-3));
    for (int t = 0; t < 3; ++t) {
      torch::NoGradGuard g;
      REQUIRE(fused_adam_step(opt, ps, make_parts(ps, 2, t)));
    }
    return ps;
  };
  auto one = run(1), two = run(2);
  for (size_t i = 0; i < one.size(); ++i) {
    CHECK(torch::equal(one[i], two[i]));
    CHECK(torch::equal(one[i].grad(), two[i].grad()));
  }
}

TEST_CASE("fused Adam declines what it does not implement and changes nothing", "[fused_adam]") {
  auto ps = make_params(11);
  const auto before = clone_params(ps);
  const auto parts = make_parts(ps, 2, 0);
  auto unchanged = [&] {
    for (size_t i = 0; i < ps.size(); ++i)
      if (!torch::equal(ps[i], before[i])) return false;
    return true;
  };
  torch::NoGradGuard g;
  {
    torch::optim::Adam opt(ps, torch::optim::AdamOptions(1e-3).weight_decay(0.01));
    CHECK_FALSE(fused_adam_step(opt, ps, parts));
  }
  {
    torch::optim::Adam opt(ps, torch::optim::AdamOptions(1e-3).amsgrad(true));
    CHECK_FALSE(fused_adam_step(opt, ps, parts));
  }
  {
    torch::optim::SGD opt(ps, torch::optim::SGDOptions(0.1));
    CHECK_FALSE(fused_adam_step(opt, ps, parts));
  }
  torch::optim::Adam opt(ps, torch::optim::AdamOptions(1e-3));
  auto missing = parts;
  missing[1][2] = torch::Tensor();  // a parameter without a gradient in one block
  CHECK_FALSE(fused_adam_step(opt, ps, missing));
  auto strided = parts;
  strided[0][1] = torch::randn({33, 256}).t();  // right shape, not contiguous
  CHECK_FALSE(fused_adam_step(opt, ps, strided));
  auto double_typed = parts;
  double_typed[0][0] = double_typed[0][0].to(torch::kDouble);
  CHECK_FALSE(fused_adam_step(opt, ps, double_typed));
  std::vector<torch::Tensor> stranger{torch::randn({3}).requires_grad_(true)};  // not in the optimizer
  CHECK_FALSE(fused_adam_step(opt, stranger, {{torch::randn({3})}}));
  CHECK(unchanged());
  CHECK(opt.state().empty());
  // A frozen parameter is skipped, as Adam skips a parameter without gradient.
  ps[3].requires_grad_(false);
  auto frozen = parts;
  for (auto& part : frozen) part[3] = torch::Tensor();
  CHECK(fused_adam_step(opt, ps, frozen));
  CHECK(torch::equal(ps[3], before[3]));
  CHECK_FALSE(torch::equal(ps[0], before[0]));
}
