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
#include "envs/manip/plan/plan_follower.h"
#include "envs/mujoco_model.h"

namespace otql::manip {

struct TaskEntry {
  std::string name, description;
  std::function<std::unique_ptr<ManipEnv>()> make;
};

// One compiled model per key, shared by every env made from it (compiled on first use).
MjModelPtr shared_scene_model(const std::string& key, const std::function<std::string()>& xml);

// The two oracles of OGBench (oracles/markov, oracles/plan): our closed-loop skills (the
// 'noisy' recipe's expert) and the keyframe-plan skills (the 'play' recipe's, plan_expert.h).
enum class Oracle { Markov, Plan };

// What data collection (collect.h) needs from a family's scripted expert.
class Expert {
 public:
  virtual ~Expert() = default;
  virtual double default_random_prob() const = 0;       // noisy data's random-action probability
  virtual int subtask_cap() const = 0;                  // steps before a subtask is abandoned
  virtual void random_start(std::mt19937_64& rng) = 0;  // objects of a data episode (after reset)
  virtual void new_subtask(std::mt19937_64& rng) = 0;
  virtual void solve_task() = 0;                         // demos: the task's own goal
  // The action to take. Markov: false when the subtask is done (the action then holds still).
  // Plan, on a subtask: false when this action uses the plan's last sample (OGBench's
  // oracle.done after select_action); on the task: false once nothing is left to do.
  virtual bool act(double a[5]) = 0;
  // The random draws of solve_task's plans (plan experts; markov experts draw nothing).
  virtual void set_seed(uint64_t) {}
  // Play data: false for a state OGBench's generator rejects the episode for (the scene's
  // health check, generate_manipspace.py:157-176).
  virtual bool healthy() const { return true; }
};

struct Family {
  std::function<std::vector<TaskEntry>()> tasks;
  // The family's expert for `env`, or nullptr when `env` belongs to another family.
  std::function<std::unique_ptr<Expert>(ManipEnv& env)> expert;
  // Its plan-oracle expert (nullptr: another family's env, or a family without plans).
  std::function<std::unique_ptr<Expert>(ManipEnv& env, const plan::PlanNoise& noise)> plan_expert;
};
const std::vector<Family>& families();  // manip_tasks.cpp

// Family glue, one per folder.
Family cube_family();    // cube/cube_family.cpp
Family puzzle_family();  // puzzle/puzzle_family.cpp
Family scene_family();   // scene/scene_family.cpp
Family boxes_family();   // boxes/boxes_family.cpp
Family microwave_family();  // microwave/microwave_family.cpp

// Throws for a family without one (plan oracles: cube, scene and puzzle only, as OGBench's).
std::unique_ptr<Expert> make_expert(ManipEnv& env, Oracle oracle = Oracle::Markov, const plan::PlanNoise& noise = {});

}  // namespace otql::manip
