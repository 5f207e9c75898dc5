// The fused inference forward against LibTorch's: same candidates, same choice, same chunks.
#include <catch2/catch.hpp>
#include <torch/torch.h>

#include "agents/actor_critic.h"
#include "otql/nn/fast_forward.h"
#include "otql/nn/fast_kernels.h"
#include "tests/nn/thread_count.h"

using namespace otql;

namespace {
void check_same(const FlowConfig& fc, const CriticConfig& cc, int64_t B, int64_t n,
                FastIsa isa = best_fast_isa()) {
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
  FastBestOfN fast(*policy->field, fc.activation, *critic, cc.activation, cc.layer_norm, fc.nfe, fc.clip, fc.clip_value,
                   isa);
  torch::manual_seed(5);
  auto got = fast.sample(c, n);
  INFO(fast_isa_name(isa) << ", B " << B << ", n " << n << ": max |fast - torch| = "
                          << (got - ref).abs().max().item<float>());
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

TEST_CASE("every compiled fused kernel matches LibTorch for every register-tile size", "[fast]") {
  // Widths that are not multiples of the 16/32-output panels, and 1..27 candidates: every row
  // tile (1..8 rows for AVX-512, 1..6 for AVX2, 4 for the generic path) and several tiles.
  FlowConfig fc;
  fc.hidden = {40, 33}, fc.nfe = 2, fc.clip = true;
  CriticConfig cc;
  cc.hidden = {37, 48}, cc.num_critics = 2;
  for (auto isa : {FastIsa::generic, FastIsa::avx2, FastIsa::avx512}) {
    if (!fast_isa_supported(isa)) continue;
    for (int64_t n : {1, 2, 3, 5, 7, 8, 9})
      for (int64_t B : {1, 3}) check_same(fc, cc, B, n, isa);
  }
}

TEST_CASE("the fused sampler gives the same chunks on 1 and 2 threads", "[fast]") {
  AgentContext ctx;
  ctx.obs_dim = 3, ctx.act_dim = 2, ctx.horizon = 4;
  torch::manual_seed(2);
  FlowConfig fc;
  fc.hidden = {64, 64};
  CriticConfig cc;
  cc.hidden = {64, 64};
  FlowPolicy policy(ctx, fc);
  CriticEnsemble critic(3, 8, cc);
  FastBestOfN fast(*policy->field, fc.activation, *critic, cc.activation, cc.layer_norm, 3, false, 1.0);
  auto c = torch::randn({40, 3});
  const int before = at::get_num_threads();
  at::set_num_threads(1);
  torch::manual_seed(9);
  auto one = fast.sample(c, 5);
  at::set_num_threads(2);
  torch::manual_seed(9);
  auto two = fast.sample(c, 5);  // 200 candidates: two blocks of 20 states
  at::set_num_threads(before);
  CHECK(torch::equal(one, two));
}

TEST_CASE("training's fused no-grad sampling matches LibTorch's: best-of-N, V-hat samples, given noise", "[fast]") {
  AgentContext ctx;
  ctx.obs_dim = 3, ctx.act_dim = 2, ctx.horizon = 2;
  torch::manual_seed(4);
  FlowConfig fc;
  fc.hidden = {48, 48}, fc.nfe = 4, fc.clip = true;
  CriticConfig cc;
  cc.hidden = {40, 40};
  FlowPolicy policy(ctx, fc);
  CriticEnsemble critic(3, 4, cc);
  auto c = torch::randn({70, 3});  // a training batch: several blocks of states
  auto actions = torch::rand({70, 4}) * 2 - 1;
  torch::manual_seed(21);
  auto ref = best_of_n(policy, critic, c, 6, 4, false);
  torch::manual_seed(21);
  auto got = best_of_n(policy, critic, c, 6, 4, true);
  CHECK(torch::allclose(got, ref, 1e-4, 1e-5));
  torch::manual_seed(22);
  auto [adv_ref, v_ref] = advantage(critic, policy, c, actions, 3, 4, false);
  torch::manual_seed(22);
  auto [adv_got, v_got] = advantage(critic, policy, c, actions, 3, 4, true);
  CHECK(torch::allclose(adv_got, adv_ref, 1e-4, 1e-5));
  CHECK(v_got == Approx(v_ref).epsilon(1e-5));
  auto z = torch::randn({70, 4});
  CHECK(torch::allclose(integrate_noise(policy->field, fc, z, c, 4, true, 1.0, true),
                        euler_sample(policy->field, z, c, 4, true, 1.0), 1e-4, 1e-5));
}

TEST_CASE("the fused critic gives every head's Q as CriticEnsemble does, on 1 and 2 threads", "[fast]") {
  torch::manual_seed(6);
  for (bool ln : {true, false}) {
    CriticConfig cc;
    cc.hidden = {40, 33, 48}, cc.num_critics = 3, cc.layer_norm = ln, cc.activation = ln ? "relu" : "gelu";
    CriticEnsemble critic(5, 7, cc);
    {
      torch::NoGradGuard g;
      for (auto& p : critic->parameters()) p.add_(torch::randn_like(p) * 0.1);
    }
    FastCritic fast(*critic);
    for (int64_t R : {1, 17, 300}) {
      auto s = torch::randn({R, 5}), a = torch::rand({R, 7}) * 2 - 1;
      torch::Tensor ref;
      {
        torch::NoGradGuard g;
        ref = critic->forward(s, a);
      }
      const int before = at::get_num_threads();
      at::set_num_threads(1);
      auto one = fast.forward(s, a);
      at::set_num_threads(2);
      auto two = fast.forward(s, a);  // 300 rows: two blocks
      at::set_num_threads(before);
      INFO("layer_norm " << ln << ", R " << R << ": max |fast - torch| = " << (one - ref).abs().max().item<float>());
      REQUIRE(one.sizes() == ref.sizes());
      CHECK(torch::allclose(one, ref, 1e-4, 1e-5));
      CHECK(torch::equal(one, two));
    }
  }
  // A TD target through the fused critic equals LibTorch's.
  CriticConfig cc;
  cc.hidden = {32, 32}, cc.num_critics = 2;
  CriticEnsemble target(3, 4, cc);
  ChunkBatch b;
  b.reward = torch::randn({20}), b.discount = torch::full({20}, 0.95), b.bootstrap = torch::ones({20});
  auto s_next = torch::randn({20, 3}), a_next = torch::rand({20, 4});
  CHECK(torch::allclose(td_target(target, b, s_next, a_next, 0.5, true), td_target(target, b, s_next, a_next, 0.5, false),
                        1e-4, 1e-5));
}

TEST_CASE("pack_layers packs pack_matrix's floats on 1 and 2 threads; borrowed weights compute what packed ones do",
          "[fast]") {
  // Widths that are and are not multiples of the 16/32-output panels, a one-output head, and
  // enough floats (> 64 K) for the panels to be split over two threads.
  const std::vector<std::pair<int64_t, int64_t>> shapes = {{13, 256}, {256, 256}, {256, 10}, {256, 1}, {37, 48}, {64, 32}};
  torch::manual_seed(3);
  std::vector<torch::Tensor> mats, biases;
  for (auto [in, out] : shapes) mats.push_back(torch::randn({in * out})), biases.push_back(torch::randn({out}));
  for (auto isa : {FastIsa::generic, FastIsa::avx2, FastIsa::avx512}) {
    if (!fast_isa_supported(isa)) continue;
    for (bool in_out : {true, false}) {
      // References: one layer at a time, serially, the bias put where each kernel reads it.
      std::vector<FastLayer> ref(shapes.size());
      for (size_t i = 0; i < shapes.size(); ++i) {
        auto [in, out] = shapes[i];
        const float* m = mats[i].data_ptr<float>();
        if (in_out) fast_kernels::pack_matrix(m, in, out, isa, ref[i]);
        else fast_kernels::pack_matrix_transposed(m, out, in, isa, ref[i]);
        auto& b = ref[i].packed.empty() ? ref[i].b : ref[i].packed_b;
        std::copy_n(biases[i].data_ptr<float>(), out, b.begin());
        // The layout itself, float by float: panel p holds W[c][p·P + j] at (p·in + c)·P + j.
        const int64_t P = fast_kernels::panel_width(isa);
        if (P == 0) continue;
        std::vector<float> naive(size_t((out + P - 1) / P * in * P), 0.f);
        for (int64_t o = 0; o < out; ++o)
          for (int64_t c = 0; c < in; ++c)
            naive[size_t(((o / P) * in + c) * P + o % P)] = in_out ? m[c * out + o] : m[o * in + c];
        INFO(fast_isa_name(isa) << (in_out ? " [in][out] " : " [out][in] ") << in << "x" << out);
        CHECK(std::equal(naive.begin(), naive.end(), ref[i].packed.begin(), ref[i].packed.end()));
      }
      for (int threads : {1, 2}) {
        test::ThreadCount tc(threads);
        std::vector<FastLayer> got(shapes.size());
        std::vector<fast_kernels::PackJob> jobs;
        for (size_t i = 0; i < shapes.size(); ++i)
          jobs.push_back({mats[i].data_ptr<float>(), in_out, shapes[i].first, shapes[i].second,
                          biases[i].data_ptr<float>(), &got[i]});
        fast_kernels::pack_layers(jobs, isa);
        for (size_t i = 0; i < shapes.size(); ++i) {
          INFO(fast_isa_name(isa) << (in_out ? " [in][out] " : " [out][in] ") << shapes[i].first << "x"
                                  << shapes[i].second << ", " << threads << " threads");
          CHECK(got[i].packed == ref[i].packed);
          CHECK(got[i].packed_b == ref[i].packed_b);
          CHECK(got[i].w == ref[i].w);
          CHECK(got[i].b == ref[i].b);
          CHECK(got[i].bw == nullptr);
        }
      }
      if (!in_out) continue;
      // Borrowed where the width allows: the very same outputs as the packed layer, bit for bit.
      std::vector<FastLayer> lent(shapes.size());
      std::vector<fast_kernels::PackJob> jobs;
      for (size_t i = 0; i < shapes.size(); ++i)
        jobs.push_back({mats[i].data_ptr<float>(), true, shapes[i].first, shapes[i].second, biases[i].data_ptr<float>(),
                        &lent[i], /*borrow=*/true});
      fast_kernels::pack_layers(jobs, isa);
      for (size_t i = 0; i < shapes.size(); ++i) {
        auto [in, out] = shapes[i];
        const bool borrowed = fast_kernels::can_borrow(out, isa);
        INFO(fast_isa_name(isa) << " " << in << "x" << out);
        CHECK((lent[i].bw != nullptr) == borrowed);
        CHECK(borrowed == (isa != FastIsa::generic && (out == 1 || out % (isa == FastIsa::avx512 ? 32 : 16) == 0)));
        for (int64_t rows : {1, 5, 8, 9, 37}) {
          auto x = torch::randn({rows, in});
          std::vector<float> y_ref(size_t(rows * out)), y_got(size_t(rows * out));
          fast_kernels::dense(isa, ref[i], x.data_ptr<float>(), rows, y_ref.data());
          fast_kernels::dense(isa, lent[i], x.data_ptr<float>(), rows, y_got.data());
          CHECK(y_got == y_ref);
        }
      }
    }
  }
  // A critic read in place gives the copied critic's Q bit for bit, on 1 and 2 threads.
  CriticConfig cc;
  cc.hidden = {64, 64}, cc.num_critics = 2;
  CriticEnsemble critic(5, 7, cc);
  auto s = torch::randn({300, 5}), a = torch::rand({300, 7});
  for (int threads : {1, 2}) {
    test::ThreadCount tc(threads);
    CHECK(torch::equal(FastCritic(*critic, best_fast_isa(), FastWeights::borrow).forward(s, a),
                       FastCritic(*critic).forward(s, a)));
  }
}
