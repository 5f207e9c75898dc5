// Adam's step fused with the sum of the row-block gradients (otql/nn/row_blocks.h): one pass
// over each parameter reads the blocks' gradient parts, sums them in block order, updates the
// moments and the parameter, and leaves the summed gradient in p.grad — instead of LibTorch's
// zero_grad, copy, sum and ~8 element-wise Adam ops per tensor, each its own pass (measured in
// `otql bench update`: 1.4 ms per step on 1 thread, 2.7 ms on 2, where OpenMP's fork per
// small op costs more than it gains).
#pragma once

#include <torch/torch.h>

#include <vector>

namespace otql {

// One step of torch::optim::Adam's rule (m ← β1·m + (1−β1)·g, v ← β2·v + (1−β2)·g²,
// p ← p − lr/(1−β1^t) · m / (√v/√(1−β2^t) + ε)) on `params`, with g = Σ_b parts[b][i] summed
// in block order, on the optimizer's own state (exp_avg, exp_avg_sq, step; created as Adam
// creates it), so checkpoints, resume and the generic path are interchangeable. Each element
// takes the same arithmetic whatever the thread count (fixed 16-element groups, the last one
// padded), so results do not depend on how the threads split the work. Returns false, having
// changed nothing, where it does not apply: not an Adam, weight decay or AMSGrad, a non-CPU,
// non-float or non-contiguous tensor, a parameter with no gradient part or not in the
// optimizer. The arithmetic is Adam's but not LibTorch's own kernels: results agree with
// opt.step() to float rounding (tested), not bit for bit.
bool fused_adam_step(torch::optim::Optimizer& opt, const std::vector<torch::Tensor>& params,
                     const std::vector<std::vector<torch::Tensor>>& parts);

}  // namespace otql
