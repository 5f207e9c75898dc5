// write_dataset's file as bytes built in memory (H5Writer's in_memory mode): nothing touches the
// disk, so the caller decides how the bytes are written and what a failed write leaves behind
// (otql serve's episode store). `name` only names the file in errors.
#pragma once

#include <string>

#include "otql/data/dataset.h"

namespace otql {

std::string dataset_image(const std::string& name, const TransitionData& d);

}  // namespace otql
