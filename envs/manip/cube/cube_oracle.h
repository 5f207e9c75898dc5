// The closed-loop ('markov') expert of the cube tasks: the pick-and-place skill
// (envs/manip/pick_place.h) on one cube at a time, in the order of CubeSequencer
// (cube_subtasks.h).
#pragma once

#include <array>
#include <vector>

#include "envs/manip/cube/cube_env.h"
#include "envs/manip/cube/cube_subtasks.h"
#include "envs/manip/pick_place.h"

namespace otql::manip {

class CubeOracle {
 public:
  explicit CubeOracle(CubeEnv& env);
  // The targets to reach (one per cube), e.g. the task's goals.
  void set_goals(const std::vector<std::array<double, 3>>& goals);
  // A single subtask (play data): cube i to `target`, the others ignored.
  void set_subtask(int cube, const std::array<double, 3>& target);
  // The next action; false once every goal is reached (the action then holds the hand still).
  bool act(double a[5]);
  bool busy() const { return active_ >= 0; }

 private:
  CubeEnv& env_;
  CubeSequencer seq_;
  std::vector<PickPlace> skills_;
  int active_ = -1;
};

}  // namespace otql::manip
