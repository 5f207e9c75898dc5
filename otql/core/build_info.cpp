#include "otql/core/build_info.h"

#include "otql_build_info.h"  // generated in the build tree

namespace otql {

std::string build_revision() { return std::string(OTQL_GIT_REVISION) + (OTQL_GIT_DIRTY ? "+dirty" : ""); }

}  // namespace otql
