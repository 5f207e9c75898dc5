// Navigate data for the ant mazes, by OGBench's recipe (data_gen_scripts/generate_locomaze.py,
// 1d41409; ../shared/locomotion-reference.md §5): each episode starts in a uniformly drawn free
// cell (±1 noise) and walks, under the maze's BFS oracle (pointmaze::MazeExpert: the centre of
// the next cell, the goal cell's centre inside it), to a uniformly drawn vertex cell's goal with
// ±1 noise; a new goal when the state after a step is within 0.5 of it ('post' timing). Each step
// the low-level policy gets obs[2:] ⊕ dir, dir = (subgoal − xy)/(‖subgoal − xy‖ + 1e−6), and the
// stored action is clip(policy + N(0, noise²), −1, 1) (noise 0.2, :24, :160-166). Episodes end
// only at the time limit; no rewards are stored (relabelled per task at load).
#pragma once

#include <functional>
#include <string>

#include "otql/data/dataset.h"

namespace otql::locomotion {

struct AntNavigateOptions {
  int episodes = 1000;       // antmaze-large: 1000 × 1000 transitions; giant: 500 × 2000
  int episode_steps = 1000;
  double noise = 0.2;
  double goal_tolerance = 0.5;
  uint64_t seed = 0;
};
// in: obs[2:] ⊕ dir (29 values); out: the policy's deterministic action (8 values).
using LowLevelPolicy = std::function<void(const float* in, float* out)>;

TransitionData collect_ant_navigate(const std::string& task, const AntNavigateOptions& opt, const LowLevelPolicy& policy);

}  // namespace otql::locomotion
