// The ant's walking expert for `otql collect` (antmaze navigate data), `otql oracle` and the tests: a SAC run
// directory trained on ant-xy (configs/antmaze/expert_ant_sac.yaml), acting deterministically
// (tanh of the mean: OGBench's temperature 0).
#pragma once

#include <memory>
#include <string>

#include "agents/agent.h"
#include "envs/locomotion/collect.h"

namespace otql {

struct WalkingExpert {
  std::unique_ptr<Agent> agent;
  locomotion::LowLevelPolicy policy;  // valid while `agent` lives
};

// Throws ConfigError "<where>: <dir>: …" when the directory holds no loadable run or its task is
// not ant-xy; `where` names the key or option ("configs/x.yaml: expert", "--expert").
WalkingExpert load_walking_expert(const std::string& dir, const std::string& where);

}  // namespace otql
