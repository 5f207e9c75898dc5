// Data parallelism over rows on the CPU: rows [0, n) are split into one contiguous block per
// intra-op thread and each thread evaluates its whole block, e.g. all Euler steps and the
// critic ranking of its states (map_row_blocks), or the forward and backward pass of its
// rows' share of a loss (row_block_gradients). The per-layer GEMMs of one update
// (1280 × 256 × 256) are too small for BLAS's own threads to scale (the GEMM itself measured
// 1.6× from 2 threads); blocks of whole passes scale by ~1.9× because the threads never
// synchronize inside a pass.
#pragma once

#include <torch/torch.h>

#include <functional>
#include <vector>

namespace otql {

// f(begin, end) → a tensor whose first dimension indexes rows [begin, end); the results
// are concatenated in row order. f runs without gradient. Serial (one call f(0, n)) on a
// non-CPU device, with one thread, inside a parallel region, or when a block would hold
// fewer than min_rows rows. Deterministic for a given thread count: the blocks are fixed.
// Random draws belong outside f (the blocks run concurrently).
torch::Tensor map_row_blocks(int64_t n, const torch::Device& device,
                             const std::function<torch::Tensor(int64_t, int64_t)>& f, int64_t min_rows = 16);

// A loss that is a sum over row blocks: the block's share of the loss (e.g. its rows' mean
// times rows/n) and optional statistics (no gradient), both summed over the blocks.
struct BlockLoss {
  torch::Tensor loss, stats;
};
struct BlockGradients {
  torch::Tensor loss, stats;  // sums over the blocks (detached)
  // parts[b][i] = d(block b's loss) / d params[i]; undefined where params[i] is unused or frozen.
  std::vector<std::vector<torch::Tensor>> parts;
  // d loss / d params: the parts summed in block order (undefined where a parameter is unused).
  std::vector<torch::Tensor> summed() const;
};
// The same blocks as map_row_blocks, each with its own autograd graph (torch::autograd::grad
// on the block's loss), run concurrently; the per-block gradients are then summed in block
// order (summed(), or inside the fused optimizer step), so the result does not depend on which
// thread finishes first. Parameters that do not require grad are skipped (their gradient
// stays undefined). One block: the plain backward pass of f(0, n). Apply with
// apply_gradients after checking loss.
BlockGradients row_block_gradients(int64_t n, const torch::Device& device, const std::vector<torch::Tensor>& params,
                                   const std::function<BlockLoss(int64_t, int64_t)>& f, int64_t min_rows = 16);

// The blocks both functions above use, for code that computes its own block results (the
// fused backward, otql/nn/fast_backward.h): how many for n rows, and body(b, lo, hi) for each
// block, one block per intra-op thread (exceptions rethrown here).
int64_t row_block_count(int64_t n, const torch::Device& device, int64_t min_rows = 16);
void for_each_row_block(int64_t n, int64_t blocks, const std::function<void(int64_t, int64_t, int64_t)>& body);

// main() on the calling thread and, at the same time, side() on a second intra-op thread (one
// parallel region of two tasks), when there are two threads and no enclosing region; else
// main(), then side(). For two serial pieces of work that touch nothing in common (the
// coupling, and a target network's EMA): a core that would idle during main() does side().
// Inside both, LibTorch ops run on their own thread only; exceptions are rethrown here.
void run_alongside(const std::function<void()>& main, const std::function<void()>& side);

// p.grad = g for each defined g (copied into the existing gradient where zero_grad left one).
void set_gradients(const std::vector<torch::Tensor>& params, const std::vector<torch::Tensor>& grads);
// One optimizer step on them: opt.zero_grad(), set_gradients, opt.step().
void apply_gradients(torch::optim::Optimizer& opt, const std::vector<torch::Tensor>& params,
                     const std::vector<torch::Tensor>& grads);
// The same for row-block gradients: an Adam step fused with the sum of the parts
// (otql/nn/fused_adam.h) where it applies, else the parts summed and the step above. Either
// way p.grad holds the summed gradient afterwards.
void apply_gradients(torch::optim::Optimizer& opt, const std::vector<torch::Tensor>& params, const BlockGradients& r);

// x.slice(0, lo, hi), or x itself when undefined (optional per-row inputs).
inline torch::Tensor rows(const torch::Tensor& x, int64_t lo, int64_t hi) {
  return x.defined() ? x.slice(0, lo, hi) : x;
}

}  // namespace otql
