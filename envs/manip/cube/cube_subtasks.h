// What the cube family's experts share, whichever skills run the subtasks (the markov
// pick-and-place of cube_oracle.h, or the plan skill of plan_expert.h):
//   - CubeSampler: data episodes' random starts and random subtasks (OGBench cube_env.py
//     initialize_episode / set_new_target with generate_manipspace.py's p_stack);
//   - CubeSequencer: the order in which a task's cubes go to their goals, respecting occupancy:
//     a cube whose target is taken by another cube waits, a stacked target waits for its
//     support; when every remaining cube waits (a swap), the first goes to a free spot first.
#pragma once

#include <array>
#include <random>
#include <vector>

#include "envs/manip/cube/cube_env.h"
#include "envs/manip/subtask.h"

namespace otql::manip {

class CubeSampler {
 public:
  explicit CubeSampler(CubeEnv& env) : env_(env) {}
  // OGBench: cubes ~ U([0.3, 0.55] × [−0.3, 0.3]) apart from each other, yaw U(0, 2π).
  void random_start(std::mt19937_64& rng);
  // A random top cube to a random spot, or (p_stack) onto another top cube: OGBench uses
  // p_stack 0.5 for an episode's first target, then U(0, 0.25) for cube-double, U(0.05, 0.35)
  // for cube-triple, 0 for single.
  Subtask sample(std::mt19937_64& rng);

 private:
  CubeEnv& env_;
  bool first_ = true;
  double p_stack_ = 0;
};

class CubeSequencer {
 public:
  explicit CubeSequencer(CubeEnv& env);
  void set_goals(const std::vector<std::array<double, 3>>& goals);  // the task: every cube
  void set_single(int cube, const std::array<double, 3>& target);   // one cube, the others ignored
  // The next cube and where it goes (its goal, or a free spot to unblock a swap); kind None
  // once every wanted cube is placed.
  Subtask next() const;
  const std::array<double, 3>& goal(int cube) const { return goals_[size_t(cube)]; }

 private:
  bool placed(int i) const;
  int choose() const;
  std::array<double, 3> free_spot(int cube) const;
  CubeEnv& env_;
  std::vector<std::array<double, 3>> goals_;
  std::vector<char> wanted_;
};

}  // namespace otql::manip
