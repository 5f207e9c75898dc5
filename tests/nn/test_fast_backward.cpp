// The fused backward (otql/nn/fast_backward.h) against LibTorch's autograd on the same
// networks and data: the critic's TD loss and the CFM loss, their values and every gradient to
// float rounding, for each activation, with and without the critic's LayerNorm, on every ISA
// this CPU has, on 1 and 2 threads (the same row blocks as row_block_gradients), with sample
// weights and a chunk mask; frozen layers keep no gradient; what it does not support says so;
// and critic_step takes the same Adam steps through it as through autograd.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/actor_critic.h"
#include "otql/nn/critic.h"
#include "otql/nn/fast_backward.h"
#include "otql/nn/flow.h"
#include "otql/nn/losses.h"
#include "otql/nn/row_blocks.h"
#include "tests/nn/thread_count.h"

using namespace otql;

namespace {

std::vector<FastIsa> isas() {
  std::vector<FastIsa> out;
  for (auto isa : {FastIsa::generic, FastIsa::avx2, FastIsa::avx512})
    if (fast_isa_supported(isa)) out.push_back(isa);
  return out;
}

// max |a − b| relative to max |b| (gradients span orders of magnitude between layers).
double rel_diff(const torch::Tensor& a, const torch::Tensor& b) {
  const double scale = std::max(1e-12, b.abs().max().item<double>());
  return (a - b).abs().max().item<double>() / scale;
}

void require_close(const BlockGradients& fast, const BlockGradients& ref, double tol) {
  REQUIRE(fast.parts.size() == ref.parts.size());  // the same row blocks
  REQUIRE(fast.loss.item<double>() == Approx(ref.loss.item<double>()).epsilon(1e-5));
  if (ref.stats.defined()) REQUIRE(fast.stats.item<double>() == Approx(ref.stats.item<double>()).epsilon(1e-5).margin(1e-6));
  for (size_t b = 0; b < ref.parts.size(); ++b)
    for (size_t i = 0; i < ref.parts[b].size(); ++i) {
      REQUIRE(fast.parts[b][i].defined() == ref.parts[b][i].defined());
      if (!ref.parts[b][i].defined()) continue;
      REQUIRE(fast.parts[b][i].sizes() == ref.parts[b][i].sizes());
      INFO("block " << b << ", parameter " << i);
      CHECK(rel_diff(fast.parts[b][i], ref.parts[b][i]) < tol);
    }
}

BlockGradients autograd_critic(CriticEnsemble& critic, const torch::Tensor& s, const torch::Tensor& a,
                               const torch::Tensor& y) {
  const int64_t B = s.size(0);
  return row_block_gradients(B, s.device(), critic->parameters(), [&](int64_t lo, int64_t hi) {
    auto q = critic->forward(s.slice(0, lo, hi), a.slice(0, lo, hi));
    auto share = (q - y.slice(0, lo, hi).unsqueeze(0)).pow(2).sum() / double(B);
    return BlockLoss{share, q.detach().sum() / double(q.size(0) * B)};
  });
}

BlockGradients autograd_cfm(VectorField& field, const torch::Tensor& z, const torch::Tensor& a, const torch::Tensor& c,
                            const torch::Tensor& t, const torch::Tensor& w, const torch::Tensor& m) {
  const int64_t B = z.size(0);
  return row_block_gradients(B, z.device(), field->parameters(), [&](int64_t lo, int64_t hi) {
    auto l = cfm_loss(field, rows(z, lo, hi), rows(a, lo, hi), rows(c, lo, hi), rows(t, lo, hi), rows(w, lo, hi),
                      rows(m, lo, hi));
    return BlockLoss{l * (double(hi - lo) / double(B)), {}};
  });
}

}  // namespace

TEST_CASE("fast backward: critic TD gradients match autograd", "[fast_backward]") {
  for (std::string act : {"gelu", "relu", "silu", "tanh"})
    for (bool ln : {true, false})
      for (int threads : {1, 2}) {
        test::ThreadCount tc(threads);
        torch::manual_seed(7);
        CriticConfig cfg;
        cfg.num_critics = 3, cfg.hidden = {64, 33, 48}, cfg.activation = act, cfg.layer_norm = ln;
        CriticEnsemble critic(11, 10, cfg);
        auto s = torch::randn({150, 11}), a = torch::randn({150, 10}), y = torch::randn({150}) * 3;
        auto ref = autograd_critic(critic, s, a, y);
        for (auto isa : isas()) {
          INFO(act << (ln ? " + LayerNorm" : "") << ", " << threads << " threads, " << fast_isa_name(isa));
          REQUIRE(fast_critic_grad_supported(*critic));
          auto fast = fast_critic_gradients(*critic, critic->parameters(), s, a, y, isa);
          REQUIRE(fast.parts.size() == size_t(threads));
          require_close(fast, ref, 2e-4);
        }
      }
}

TEST_CASE("fast backward: CFM gradients match autograd, with weights and a chunk mask", "[fast_backward]") {
  for (std::string act : {"gelu", "relu", "silu", "tanh"})
    for (std::string time : {"fourier", "raw"})
      for (int threads : {1, 2}) {
        test::ThreadCount tc(threads);
        torch::manual_seed(3);
        FlowConfig cfg;
        cfg.hidden = {64, 40, 64}, cfg.activation = act, cfg.time_features = time;
        VectorField field(10, 7, cfg);
        const int64_t B = 130;
        auto z = torch::randn({B, 10}), a = torch::randn({B, 10}), c = torch::randn({B, 7}), t = torch::rand({B});
        auto w = torch::rand({B}) * 2;
        auto m = (torch::rand({B, 10}) > 0.2).to(torch::kFloat);
        for (bool weighted : {false, true}) {
          auto wv = weighted ? w : torch::Tensor(), mv = weighted ? m : torch::Tensor();
          auto ref = autograd_cfm(field, z, a, c, t, wv, mv);
          REQUIRE(fast_cfm_grad_supported(*field, field->parameters()));
          for (auto isa : isas()) {
            INFO(act << ", time " << time << ", " << threads << " threads, " << fast_isa_name(isa)
                     << (weighted ? ", weights + mask" : ""));
            auto fast = fast_cfm_gradients(*field, act, field->parameters(), z, a, c, t, wv, mv, isa);
            require_close(fast, ref, 2e-4);
          }
        }
      }
}

TEST_CASE("fast backward: frozen layers keep no gradient", "[fast_backward]") {
  torch::manual_seed(5);
  CriticConfig cfg;
  cfg.num_critics = 2, cfg.hidden = {32, 32};
  CriticEnsemble critic(4, 6, cfg);
  critic->layers()[0]->weight.requires_grad_(false);
  critic->layers()[2]->bias.requires_grad_(false);
  auto s = torch::randn({40, 4}), a = torch::randn({40, 6}), y = torch::randn({40});
  auto ref = autograd_critic(critic, s, a, y);
  auto fast = fast_critic_gradients(*critic, critic->parameters(), s, a, y);
  require_close(fast, ref, 2e-4);
  REQUIRE_FALSE(fast.parts[0][0].defined());
}

TEST_CASE("fast backward: what it does not support is reported, not approximated", "[fast_backward]") {
  FlowConfig cfg;
  cfg.hidden = {16, 16}, cfg.layer_norm = true;  // LayerNorm with affine parameters
  VectorField with_ln(4, 3, cfg);
  CHECK_FALSE(fast_cfm_grad_supported(*with_ln, with_ln->parameters()));
  cfg.layer_norm = false;
  VectorField plain(4, 3, cfg);
  CHECK(fast_cfm_grad_supported(*plain, plain->parameters()));
  auto extra = torch::zeros({3}, torch::requires_grad());  // a trainable tensor outside the MLP
  auto params = plain->parameters();
  params.push_back(extra);
  CHECK_FALSE(fast_cfm_grad_supported(*plain, params));
  CriticConfig cc;
  CriticEnsemble critic(3, 2, cc);
  critic->to(torch::kDouble);
  CHECK_FALSE(fast_critic_grad_supported(*critic));
}

TEST_CASE("fast backward: critic_step takes the same Adam steps either way", "[fast_backward]") {
  torch::manual_seed(11);
  CriticConfig cfg;
  cfg.num_critics = 2, cfg.hidden = {48, 48};
  CriticEnsemble a(5, 8, cfg), b(5, 8, cfg);
  hard_update(*b, *a);
  torch::optim::Adam oa(a->parameters(), torch::optim::AdamOptions(3e-4)), ob(b->parameters(), torch::optim::AdamOptions(3e-4));
  for (int step = 0; step < 3; ++step) {
    auto s = torch::randn({64, 5}), act = torch::randn({64, 8}), y = torch::randn({64});
    auto ma = critic_step(a, oa, s, act, y, /*fused=*/true);
    auto mb = critic_step(b, ob, s, act, y, /*fused=*/false);
    REQUIRE(ma.size() == mb.size());
    for (size_t i = 0; i < ma.size(); ++i) CHECK(ma[i].second == Approx(mb[i].second).epsilon(1e-5).margin(1e-6));
  }
  auto pa = a->parameters(), pb = b->parameters();
  for (size_t i = 0; i < pa.size(); ++i) CHECK((pa[i] - pb[i]).abs().max().item<double>() < 1e-5);
}
