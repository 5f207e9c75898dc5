// The names and descriptions of the registered agents, without pulling in torch (for the CLI's
// `otql list agents`; the registry itself is agents/agent.h).
#pragma once

#include <string>
#include <utility>
#include <vector>

namespace otql {

std::vector<std::pair<std::string, std::string>> agent_catalog();

}  // namespace otql
