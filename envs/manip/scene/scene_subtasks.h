// What the scene family's experts share, whichever skills run the subtasks (the markov skills
// of scene_oracle.h, or the plan skills of plan_expert.h):
//   - SceneSampler: data episodes' random starts and random subtasks (OGBench scene_env.py
//     initialize_episode / set_new_target);
//   - SceneSequencer: the order of a task's subtasks, each possible when it starts: a locked
//     slide is unlocked before it is dragged, the drawer opened before the cube goes in (or
//     comes out) and closed after it if the goal says so, the buttons set to their goal states
//     last (re-locking). It looks at the state each time it is asked, so a disturbance or a
//     stray press is corrected.
#pragma once

#include <random>

#include "envs/manip/scene/scene_env.h"
#include "envs/manip/subtask.h"

namespace otql::manip {

// OGBench scene_env.py:36: object (and cube target) sampling box.
constexpr double kSceneCubeLow[2] = {0.3, -0.07}, kSceneCubeHigh[2] = {0.45, 0.18};

class SceneSampler {
 public:
  explicit SceneSampler(SceneEnv& env) : env_(env) {}
  // OGBench data collection: the cube ~ U(box), yaw U(0, 2π); random button states; drawer
  // U(−0.16, 0), window U(0, 0.2); each lock holds its slide where it is.
  void random_start(std::mt19937_64& rng);
  // OGBench's set_new_target: a subtask drawn with weights cube 1 (0 while it is in the drawer),
  // buttons 1, drawer and window 1 each (0.25 while locked: the attempt fails, as in OGBench's
  // data); the cube goes to a random spot, or w.p. 0.3 into the drawer when it is open
  // (q < −0.12); a button is pressed; a slide goes to its other end.
  Subtask sample(std::mt19937_64& rng);

 private:
  SceneEnv& env_;
};

class SceneSequencer {
 public:
  explicit SceneSequencer(SceneEnv& env) : env_(env) {}
  // The whole task: reach `goal` (cube_in_drawer: the cube's goal is inside the drawer).
  void set_goal(const SceneState& goal, bool cube_in_drawer) { goal_ = goal, goal_in_drawer_ = cube_in_drawer; }
  Subtask next() const;  // kind None: the goal is reached

 private:
  Subtask unlock_or_drag(int slide, double goal) const;
  SceneEnv& env_;
  SceneState goal_{};
  bool goal_in_drawer_ = false;
};

}  // namespace otql::manip
