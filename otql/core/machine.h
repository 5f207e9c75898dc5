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
