// What machine a figure was measured on: CPU model, cores, threads used, BLAS, LibTorch version.
#pragma once

#include <string>

#include "otql/json.h"

namespace otql {

// Sets LibTorch's intra-op threads (0 = all cores; Debian's LibTorch starts at 1).
int configure_threads(int requested);
Json machine_info();
std::string machine_line();  // one line for logs and tables

}  // namespace otql
