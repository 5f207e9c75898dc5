// How a manipulation task family plugs in (mujoco_mpc style: one folder per family holding its
// MJCF, env, expert and this glue). A family provides its task entries and, for data
// collection, an Expert; envs/manip/manip_tasks.cpp lists the families.
#pragma once

#include <functional>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "envs/manip/manip_env.h"
#include "envs/mujoco_model.h"

namespace otql::manip {

struct TaskEntry {
  std::string name, description;
  std::function<std::unique_ptr<ManipEnv>()> make;
};

// One compiled model per key, shared by every env made from it (compiled on first use).
MjModelPtr shared_scene_model(const std::string& key, const std::function<std::string()>& xml);

// What data collection (collect.h) needs from a family's scripted expert.
class Expert {
 public:
  virtual ~Expert() = default;
  virtual double default_random_prob() const = 0;       // play data's random-action probability
  virtual int subtask_cap() const = 0;                  // steps before a subtask is abandoned
  virtual void random_start(std::mt19937_64& rng) = 0;  // objects of a play episode (after reset)
  virtual void new_subtask(std::mt19937_64& rng) = 0;
  virtual void solve_task() = 0;                         // demos: the task's own goal
  virtual bool act(double a[5]) = 0;                     // false when the subtask is done
};

struct Family {
  std::function<std::vector<TaskEntry>()> tasks;
  // The family's expert for `env`, or nullptr when `env` belongs to another family.
  std::function<std::unique_ptr<Expert>(ManipEnv& env)> expert;
};
const std::vector<Family>& families();  // manip_tasks.cpp

// Family glue, one per folder.
Family cube_family();    // cube/cube_family.cpp
Family puzzle_family();  // puzzle/puzzle_family.cpp
Family scene_family();   // scene/scene_family.cpp
Family boxes_family();   // boxes/boxes_family.cpp
Family microwave_family();  // microwave/microwave_family.cpp

std::unique_ptr<Expert> make_expert(ManipEnv& env);  // throws for a family without one

}  // namespace otql::manip
