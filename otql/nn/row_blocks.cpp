#include "otql/nn/row_blocks.h"

#include "otql/core/profile.h"
#include "otql/nn/fused_adam.h"

#include <ATen/Parallel.h>

#include <algorithm>
#include <vector>

namespace otql {

namespace {
// Number of blocks for n rows: one per intra-op thread, none under min_rows rows.
int64_t block_count(int64_t n, const torch::Device& device, int64_t min_rows) {
  if (!device.is_cpu() || at::in_parallel_region()) return 1;
  const int64_t blocks = std::min<int64_t>(at::get_num_threads(), n / std::max<int64_t>(1, min_rows));
  return std::max<int64_t>(1, blocks);
}

// Runs body(b, lo, hi) for each block b, one block per thread. Grain 1: one block index
// per thread; nested ATen ops (and an OpenMP OpenBLAS) then run serially on that thread.
// at::parallel_for rethrows a block's exception here.
template <class Body>
void for_each_block(int64_t n, int64_t blocks, const Body& body) {
  const int64_t per = (n + blocks - 1) / blocks;
  at::parallel_for(0, blocks, 1, [&](int64_t b0, int64_t b1) {
    for (int64_t b = b0; b < b1; ++b) {
      const int64_t lo = b * per, hi = std::min(n, lo + per);
      if (lo < hi) body(b, lo, hi);
    }
  });
}
}  // namespace

int64_t row_block_count(int64_t n, const torch::Device& device, int64_t min_rows) {
  return block_count(n, device, min_rows);
}

void for_each_row_block(int64_t n, int64_t blocks, const std::function<void(int64_t, int64_t, int64_t)>& body) {
  if (blocks <= 1) {
    if (n > 0) body(0, 0, n);
    return;
  }
  for_each_block(n, blocks, body);
}

void run_alongside(const std::function<void()>& main, const std::function<void()>& side) {
  if (!side) return main();
  if (at::in_parallel_region() || at::get_num_threads() < 2) {
    main();
    return side();
  }
  // Two tasks on a team of at least two: the calling thread (thread 0) takes task 0.
  at::parallel_for(0, 2, 1, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) i == 0 ? main() : side();
  });
}

torch::Tensor map_row_blocks(int64_t n, const torch::Device& device,
                             const std::function<torch::Tensor(int64_t, int64_t)>& f, int64_t min_rows) {
  const int64_t blocks = block_count(n, device, min_rows);
  if (blocks == 1) {
    torch::NoGradGuard g;
    return f(0, n);
  }
  std::vector<torch::Tensor> parts(static_cast<size_t>(blocks));
  for_each_block(n, blocks, [&](int64_t b, int64_t lo, int64_t hi) {
    torch::NoGradGuard g;  // grad mode is thread-local
    parts[size_t(b)] = f(lo, hi);
  });
  std::vector<torch::Tensor> nonempty;
  for (auto& p : parts)
    if (p.defined()) nonempty.push_back(std::move(p));
  return torch::cat(nonempty, 0);
}

BlockGradients row_block_gradients(int64_t n, const torch::Device& device, const std::vector<torch::Tensor>& params,
                                   const std::function<BlockLoss(int64_t, int64_t)>& f, int64_t min_rows) {
  std::vector<torch::Tensor> trainable;
  std::vector<size_t> where;
  for (size_t i = 0; i < params.size(); ++i)
    if (params[i].requires_grad()) trainable.push_back(params[i]), where.push_back(i);
  const int64_t blocks = block_count(n, device, min_rows);
  std::vector<BlockLoss> losses(static_cast<size_t>(blocks));
  std::vector<std::vector<torch::Tensor>> grads(static_cast<size_t>(blocks));
  auto run = [&](int64_t b, int64_t lo, int64_t hi) {
    torch::AutoGradMode enable(true);
    auto& out = losses[size_t(b)];
    out = f(lo, hi);
    if (!trainable.empty())
      grads[size_t(b)] = torch::autograd::grad({out.loss}, trainable, /*grad_outputs=*/{}, /*retain_graph=*/false,
                                               /*create_graph=*/false, /*allow_unused=*/true);
    out.loss = out.loss.detach();
    if (out.stats.defined()) out.stats = out.stats.detach();
  };
  if (blocks == 1)
    run(0, 0, n);
  else
    for_each_block(n, blocks, run);

  BlockGradients r;
  for (size_t b = 0; b < losses.size(); ++b) {
    if (!losses[b].loss.defined()) continue;  // an empty block
    r.loss = r.loss.defined() ? r.loss + losses[b].loss : losses[b].loss;
    if (losses[b].stats.defined()) r.stats = r.stats.defined() ? r.stats + losses[b].stats : losses[b].stats;
    std::vector<torch::Tensor> part(params.size());
    for (size_t j = 0; j < grads[b].size(); ++j) part[where[j]] = grads[b][j];
    r.parts.push_back(std::move(part));
  }
  return r;
}

std::vector<torch::Tensor> BlockGradients::summed() const {
  ScopedPhase phase("grad_sum");
  std::vector<torch::Tensor> sum(parts.empty() ? 0 : parts[0].size());
  for (const auto& part : parts)
    for (size_t i = 0; i < part.size() && i < sum.size(); ++i)
      if (part[i].defined()) sum[i] = sum[i].defined() ? sum[i] + part[i] : part[i];
  return sum;
}

void set_gradients(const std::vector<torch::Tensor>& params, const std::vector<torch::Tensor>& grads) {
  for (size_t i = 0; i < params.size() && i < grads.size(); ++i)
    if (grads[i].defined()) {
      auto p = params[i];
      // Copied, not aliased: autograd may return an expanded view (e.g. a broadcast bias),
      // which the next zero_grad could not zero in place.
      if (p.grad().defined())
        p.mutable_grad().copy_(grads[i]);
      else
        p.mutable_grad() = grads[i].detach().clone(at::MemoryFormat::Contiguous);
    }
}

void apply_gradients(torch::optim::Optimizer& opt, const std::vector<torch::Tensor>& params,
                     const std::vector<torch::Tensor>& grads) {
  ScopedPhase phase("optimizer");
  opt.zero_grad();
  set_gradients(params, grads);
  opt.step();
}

void apply_gradients(torch::optim::Optimizer& opt, const std::vector<torch::Tensor>& params, const BlockGradients& r) {
  {
    ScopedPhase phase("optimizer");
    torch::NoGradGuard g;
    if (fused_adam_step(opt, params, r.parts)) return;
  }
  apply_gradients(opt, params, r.summed());
}

}  // namespace otql
