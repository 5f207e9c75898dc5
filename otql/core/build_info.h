// Which source the running binary was built from: the git commit and whether the tree held
// uncommitted changes, read at build time (cmake/build_info.cmake). Every machine line and
// report names it, so a result can be traced to its code.
#pragma once

#include <string>

namespace otql {

// "<12 hex digits>", "<12 hex digits>+dirty", or "unknown" (built without git metadata).
std::string build_revision();

}  // namespace otql
