// The task registry (mujoco_mpc style): plain functions returning the available tasks.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"

namespace otql {

struct TaskInfo {
  std::string name;         // e.g. pointmaze-medium-task1
  std::string description;
};

std::vector<TaskInfo> registered_tasks();

// Creates a task by name; throws std::invalid_argument listing the known names otherwise.
// Tasks of one family share one compiled mjModel (each Env owns its mjData).
std::unique_ptr<Env> make_task(const std::string& name);

}  // namespace otql
