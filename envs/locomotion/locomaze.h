// OGBench's locomaze single-task envs (antmaze-<maze>-navigate-singletask-task<k>-v0 and
// humanoidmaze-…: ogbench/locomaze/maze.py with ant.py / humanoid.py, 1d41409;
// ../shared/locomotion-reference.md §1-3): the ant (ant.h) or the humanoid (humanoid.h)
// in the point maze's grids and tasks (pointmaze/maze.h: same cells, same centres x = 4j − 4,
// y = 4i − 4), walls boxes of half-size (2, 2, 1) at z 1 with contype = conaffinity = 1 and the
// ant's geom defaults, the floor at (2(W − 3), 2(H − 3)) of half-size (2W, 2H).
//   ant:      observation qpos (15) ⊕ qvel (14) = 29 (x, y first); action 8; 10 Hz; 1000 steps
//   humanoid: observation 69 (humanoid.py:106-131: root xy, qpos[7:28], head height, hands and
//             feet in the torso's frame, the torso's world-z row, its subtree COM velocity,
//             qvel); action 21; 40 Hz (mj_step2, 4 × mj_step, mj_step1); 2000 steps
//   reset: the robot's reset noise, then qpos[0:2] = the start cell's centre + U(−1, 1) per axis
//          (maze.py:373-431: its random steps shape only the goal observation, which the
//          single-task envs do not return)
//   success ("pre" timing): ‖qpos[0:2] − goal centre‖ ≤ 0.5 before the step; reward success − 1;
//          terminated on success
#pragma once

#include <random>

#include "envs/env.h"
#include "envs/locomotion/ant.h"
#include "envs/locomotion/humanoid.h"
#include "envs/locomotion/walker.h"
#include "envs/pointmaze/maze.h"

namespace otql::locomotion {

// The maze's MJCF with the robot.
std::string locomaze_mjcf(const pointmaze::Maze& maze, Walker walker);

class LocoMazeEnv : public Env {
 public:
  LocoMazeEnv(std::string name, Walker walker, std::shared_ptr<const pointmaze::Maze> maze, MjModelPtr model,
              pointmaze::Cell start, pointmaze::Cell goal);
  std::string name() const override { return name_; }
  const BoxSpace& observation_space() const override { return obs_space_; }
  const BoxSpace& action_space() const override { return act_space_; }
  int max_episode_steps() const override { return walker_ == Walker::Ant ? 1000 : 2000; }
  double control_hz() const override { return walker_ == Walker::Ant ? 10.0 : 40.0; }
  Walker walker() const { return walker_; }
  void reset(uint64_t seed, float* obs) override;
  StepResult step(const float* action, float* obs) override;
  bool success_from_obs(const float* obs) const override;
  std::vector<double> get_state() const override;
  void set_state(const std::vector<double>& state) override;
  const mjModel_* mj_model() const override { return model_.get(); }
  const mjData_* mj_data() const override { return data_.get(); }
  // Dynamics only (navigate collection): the ant's reset noise from `rng`, then its xy at (x, y).
  void reset_at(std::mt19937_64& rng, double x, double y);
  bool physics_step(const float* action);  // false if the simulator became unstable
  const mjData_* data() const { return data_.get(); }
  void observe(float* obs) const { write_obs(obs); }
  const pointmaze::Maze& maze() const { return *maze_; }
  pointmaze::Cell goal_cell() const { return goal_; }

  static constexpr double kGoalTolerance = 0.5;  // maze.py:86 (ant and humanoid)
  static constexpr double kStartNoise = 1.0;     // maze.py: ±1 per axis

 private:
  void write_obs(float* obs) const;
  std::string name_;
  Walker walker_;
  std::shared_ptr<const pointmaze::Maze> maze_;
  MjModelPtr model_;
  MjDataPtr data_;
  pointmaze::Cell start_, goal_;
  double goal_x_ = 0, goal_y_ = 0;
  BoxSpace obs_space_, act_space_;
  int t_ = 0;
};

}  // namespace otql::locomotion
