// Flow network, Euler integration and the flow-matching losses.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "otql/ot/coupling.h"
#include "otql/nn/flow.h"
#include "otql/nn/losses.h"

using namespace otql;

namespace {
// A vector field that is one Linear layer (no hidden layers) with chosen weights.
VectorField linear_field(int64_t d, const torch::Tensor& weight, const torch::Tensor& bias) {
  FlowConfig cfg;
  cfg.hidden = {};
  cfg.time_features = "raw";
  VectorField f(d, 0, cfg);
  torch::NoGradGuard g;
  for (auto& p : f->named_parameters()) {
    if (p.key().find("weight") != std::string::npos) p.value().copy_(weight);
    if (p.key().find("bias") != std::string::npos) p.value().copy_(bias);
  }
  return f;
}
}  // namespace

TEST_CASE("Euler with NFE = 1 is exact on a constant field", "[flow]") {
  const int64_t d = 3;
  auto bias = torch::tensor({0.5f, -1.0f, 2.0f});
  // input = [x (3), t (1)]: zero weights → v(t, x) = bias, whose flow is x1 = x0 + bias exactly.
  auto field = linear_field(d, torch::zeros({d, d + 1}), bias);
  auto z = torch::randn({5, d});
  auto x1 = euler_sample(field, z, torch::Tensor(), 1);
  CHECK((x1 - (z + bias)).abs().max().item<float>() < 1e-6);
  CHECK((euler_sample(field, z, torch::Tensor(), 7) - x1).abs().max().item<float>() < 1e-5);
}

TEST_CASE("Euler follows its update rule on a linear field", "[flow]") {
  // v(t, x) = 0.5 x: Euler with N steps gives x (1 + 0.5/N)^N.
  const int64_t d = 2;
  auto w = torch::zeros({d, d + 1});
  w.index_put_({0, 0}, 0.5);
  w.index_put_({1, 1}, 0.5);
  auto field = linear_field(d, w, torch::zeros({d}));
  auto z = torch::randn({4, d});
  for (int64_t nfe : {1, 2, 10}) {
    auto x = euler_sample(field, z, torch::Tensor(), nfe);
    const double gain = std::pow(1.0 + 0.5 / double(nfe), double(nfe));
    CHECK((x - z * gain).abs().max().item<double>() < 1e-5);
  }
}

TEST_CASE("clipping keeps samples in range", "[flow]") {
  auto field = linear_field(2, torch::zeros({2, 3}), torch::tensor({5.0f, -5.0f}));
  auto x = euler_sample(field, torch::zeros({3, 2}), torch::Tensor(), 2, /*clip=*/true, 1.0);
  CHECK(x.abs().max().item<float>() <= 1.0f);
}

TEST_CASE("CFM loss decreases on a fixed toy problem", "[flow]") {
  torch::manual_seed(11);
  FlowConfig cfg;
  cfg.hidden = {64, 64};
  VectorField field(2, 1, cfg);
  torch::optim::Adam opt(field->parameters(), torch::optim::AdamOptions(3e-3));
  auto a = torch::randn({256, 2}) * 0.3 + torch::tensor({2.0f, -1.0f});
  auto c = torch::ones({256, 1});
  auto eval_loss = [&] {
    torch::manual_seed(99);
    torch::NoGradGuard g;
    return cfm_loss(field, torch::randn({256, 2}), a, c, torch::rand({256})).item<double>();
  };
  const double before = eval_loss();
  for (int step = 0; step < 300; ++step) {
    auto loss = cfm_loss(field, torch::randn({256, 2}), a, c, torch::rand({256}));
    opt.zero_grad();
    loss.backward();
    opt.step();
  }
  const double after = eval_loss();
  INFO("before " << before << " after " << after);
  CHECK(after < 0.5 * before);
}

TEST_CASE("the CFM loss equals its formula", "[flow]") {
  torch::manual_seed(12);
  FlowConfig cfg;
  cfg.hidden = {8};
  VectorField field(2, 1, cfg);
  auto z = torch::randn({6, 2}), a = torch::randn({6, 2}), c = torch::randn({6, 1}), t = torch::rand({6});
  auto w = torch::rand({6});
  auto xt = t.unsqueeze(1) * a + (1 - t.unsqueeze(1)) * z;
  auto manual = (w * (field->forward(t, xt, c) - (a - z)).pow(2).sum(1)).mean();
  CHECK(cfm_loss(field, z, a, c, t, w).item<double>() == Approx(manual.item<double>()));
}

TEST_CASE("EWFM weights are min(e^{lambda A}, w_max) over their mean, finite at +-1e4", "[flow]") {
  auto adv = torch::tensor({0.0, 1.0, 2.0, 10.0});
  auto w = ewfm_weights(adv, 1.0, 20.0);
  auto raw = torch::tensor({1.0, std::exp(1.0), std::exp(2.0), 20.0});
  CHECK((w - raw / raw.mean()).abs().max().item<double>() < 1e-5);
  auto extreme = ewfm_weights(torch::tensor({1e4, -1e4, 0.0}), 1.0, 100.0);
  CHECK(torch::isfinite(extreme).all().item<bool>());
  CHECK(extreme.mean().item<double>() == Approx(1.0));
  auto all_low = ewfm_weights(torch::full({4}, -1e4), 1.0, 100.0);
  CHECK(torch::isfinite(all_low).all().item<bool>());
}

TEST_CASE("check_finite reports NaN losses", "[flow]") {
  CHECK_THROWS_AS(check_finite(torch::tensor({1.0f, NAN}), "loss"), NumericalError);
  CHECK_NOTHROW(check_finite(torch::tensor({1.0, 2.0}), "loss"));
}

TEST_CASE("Fourier time features are saved with the model", "[flow]") {
  FlowConfig cfg;
  cfg.hidden = {8};
  VectorField field(2, 0, cfg);
  bool found = false;
  for (const auto& b : field->named_buffers()) found |= b.key() == "freqs";
  CHECK(found);
}
