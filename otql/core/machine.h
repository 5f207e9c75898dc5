// What machine a figure was measured on: CPU model, cores, threads used, BLAS, LibTorch version.
#pragma once

#include <string>

#include "otql/core/json.h"

namespace otql {

// Sets LibTorch's intra-op threads (0 = all cores; Debian's LibTorch starts at 1) and
// OpenBLAS's (0 = auto). An OpenMP OpenBLAS runs on LibTorch's OpenMP threads, so auto gives
// it the same count; a pthread OpenBLAS keeps a second pool, and both pools spin while
// waiting: on 2 cores, 2 OpenMP + 2 OpenBLAS pthreads made a small-MLP training step 2.7x
// slower than 2 + 1 (measured here), so auto gives it 1.
int configure_threads(int requested, int blas_threads = 0);

// Runs the enclosing scope's LibTorch ops (and an OpenMP OpenBLAS's, which follows the same
// OpenMP setting) on the calling thread alone, and restores the thread count on exit. For
// phases made of many small ops, e.g. the coupling of one batch (a 256 × 256 cost matrix,
// checks, sampling): each op on 2 threads paid a fork/join larger than its work, so the phase
// took 1.7–2.5× longer on 2 threads than on 1 (bench update, sessions 12–13). Inside a
// parallel region, or with 1 thread already, it does nothing.
class SerialThreads {
 public:
  SerialThreads();
  ~SerialThreads();
  SerialThreads(const SerialThreads&) = delete;
  SerialThreads& operator=(const SerialThreads&) = delete;

 private:
  int saved_ = 0;  // the thread count to restore; 0: nothing changed
};

Json machine_info();
std::string machine_line();  // one line for logs and tables

// Keeps freed tensor memory in the heap instead of returning it to the kernel. glibc serves
// blocks over 128 KiB with mmap and unmaps them on free, so every 256×256 temporary paid fresh
// page faults: a wCOT coupling step took 4.7 ms instead of 0.6 ms (measured here). Idempotent.
void tune_allocator();

// The --json report of a benchmark or study: {"machine": {...}, "settings": {...}, "rows": [...]},
// written atomically; no-op if `path` is empty.
void write_report_json(const std::string& path, const Json& rows, const Json& settings = Json());

}  // namespace otql
