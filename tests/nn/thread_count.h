// Runs a test body with `n` LibTorch intra-op threads, restoring the previous count.
#pragma once

#include <ATen/Parallel.h>

namespace otql::test {

struct ThreadCount {
  explicit ThreadCount(int n) : before(at::get_num_threads()) { at::set_num_threads(n); }
  ~ThreadCount() { at::set_num_threads(before); }
  ThreadCount(const ThreadCount&) = delete;
  ThreadCount& operator=(const ThreadCount&) = delete;
  int before;
};

}  // namespace otql::test
