// Navigate-style data for the point mazes (OGBench "navigate", data_gen_scripts/
// generate_locomaze.py): episodes start in a random free cell (±1 noise), a noisy BFS oracle
// walks to a random vertex cell's noisy goal, draws a new one on arrival, and episodes end only
// on the time limit. OGBench stores episode_steps + 1 rows and drops the last observation at
// load; we store the episode_steps transitions (s, a, s′) directly: the same data.
#pragma once

#include <cstdint>
#include <memory>
#include <random>
#include <string>

#include "envs/pointmaze/pointmaze_env.h"
#include "otql/data/dataset.h"

namespace otql::pointmaze {

// The navigate recipe's goals (shared with the walkers' collection, envs/locomotion/collect.h):
// a uniformly drawn vertex cell, the BFS oracle heading for it, and the goal point its centre
// ± U(−1, 1) per axis (the data env's goal noise).
class NavigateGoals {
 public:
  explicit NavigateGoals(std::shared_ptr<const Maze> maze);
  void draw(std::mt19937_64& rng);
  const MazeExpert& oracle() const { return oracle_; }
  double x() const { return gx_; }
  double y() const { return gy_; }

 private:
  std::vector<Cell> goals_;
  MazeExpert oracle_;
  double gx_ = 0, gy_ = 0;
};

struct NavigateOptions {
  int episodes = 1000;
  int episode_steps = 1000;
  double noise = 0.5;  // Gaussian action noise σ (actions clipped to [−1, 1])
  uint64_t seed = 0;
  double goal_tolerance = 1.0;  // arrival radius around the noisy goal
};

// The task only picks the maze; no rewards/terminals are stored (relabelled at load time).
TransitionData collect_navigate(const std::string& task, const NavigateOptions& opt);

}  // namespace otql::pointmaze
