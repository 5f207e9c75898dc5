// The manipulation families' part of the task registry (envs/registry.cpp): names,
// descriptions and construction, one compiled mjModel per family shared by its envs.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"

namespace otql::manip {

struct ManipTaskInfo {
  std::string name, description;
};
std::vector<ManipTaskInfo> manip_tasks();
// nullptr when `name` is not a manipulation task.
std::unique_ptr<Env> make_manip_task(const std::string& name);

}  // namespace otql::manip
