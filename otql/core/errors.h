// Error types shared across otql (torch-free, so any TU can catch them).
#pragma once

#include <stdexcept>

namespace otql {

// A NaN/Inf detected in a loss, a plan or a network output: never continued past silently.
struct NumericalError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

// A file could not be written (disk full, quota, permissions): the run stops (exit 4); what was
// written before (the last complete checkpoint, earlier CSV rows) is intact.
struct IoError : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace otql
