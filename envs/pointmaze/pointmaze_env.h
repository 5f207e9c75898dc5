// A single-task point maze: reach the goal cell from the start cell (OGBench pointmaze dynamics).
// Each control step adds 0.2·action to the position, zeroes the velocity and runs 5 physics
// steps of 0.02 s (10 Hz control), so contacts push the point back out of walls.
// Observation: the 2-D position. Reward: success − 1; the episode ends at success or after
// max_steps. Success: within goal_tolerance of the episode's goal, which is the goal cell's
// centre plus uniform ±goal_noise per axis drawn at reset (OGBench). Dataset relabelling has
// one fixed goal for all stored states (OGBench uses one noisy draw); ours is the centre.
#pragma once

#include <memory>
#include <random>

#include "envs/env.h"
#include "envs/mujoco_model.h"
#include "envs/pointmaze/maze.h"

namespace otql::pointmaze {

struct PointMazeOptions {
  double start_noise = 1.0;     // uniform ±noise per axis on the start position
  double goal_noise = 1.0;      // uniform ±noise per axis on the goal position
  double goal_tolerance = 1.0;
  int max_steps = 1000;
  double action_scale = 0.2;
  int physics_steps = 5;
  double point_radius = 0.5;
  // Skip mj_step when the point is strictly clear of every wall (see physics_step): the
  // result is the same to the bit (tested), at a fraction of the cost.
  bool skip_contact_free = true;
};

class PointMazeEnv : public Env {
 public:
  PointMazeEnv(std::string name, std::shared_ptr<const Maze> maze, MjModelPtr model, Cell start, Cell goal,
               PointMazeOptions opt = {});

  std::string name() const override { return name_; }
  const BoxSpace& observation_space() const override { return obs_space_; }
  const BoxSpace& action_space() const override { return act_space_; }
  int max_episode_steps() const override { return opt_.max_steps; }
  void reset(uint64_t seed, float* obs) override;
  StepResult step(const float* action, float* obs) override;

  const Maze& maze() const { return *maze_; }
  Cell goal_cell() const { return goal_; }
  bool is_success(double x, double y) const;  // against this episode's (noisy) goal
  bool success_from_obs(const float* obs) const override;  // against the goal cell's centre
  std::vector<double> get_state() const override;
  void set_state(const std::vector<double>& state) override;
  void goal_position(double& x, double& y) const { x = goal_x_, y = goal_y_; }
  // Dynamics only (no reward, no time limit): for dataset collection.
  void reset_to(double x, double y);
  bool physics_step(const float* action);  // false if the simulator became unstable
  const mjData* data() const { return data_.get(); }  // qpos, qvel, time (poses may be stale)
  int64_t skipped_steps() const { return skipped_; }  // control steps that needed no mj_step

 private:
  void write_obs(float* obs) const;
  bool clear_of_walls(double x, double y) const;
  std::string name_;
  std::shared_ptr<const Maze> maze_;
  MjModelPtr model_;
  MjDataPtr data_;
  Cell start_, goal_;
  double goal_x_ = 0, goal_y_ = 0;    // this episode's goal
  int64_t skipped_ = 0;
  double centre_x_ = 0, centre_y_ = 0;  // the goal cell's centre
  PointMazeOptions opt_;
  BoxSpace obs_space_, act_space_;
  int t_ = 0;
};

// The navigate-style BFS oracle: heads for the neighbouring cell with the lowest BFS distance
// to its goal cell, then for the goal cell's centre. Noise is the caller's business.
class MazeExpert {
 public:
  explicit MazeExpert(std::shared_ptr<const Maze> maze);
  void set_goal(const Cell& goal);  // heads for the goal cell's centre
  // Inside the goal cell, head for this point instead (an episode's noisy goal).
  void set_goal_point(double x, double y) { goal_x_ = x, goal_y_ = y; }
  const Cell& goal() const { return goal_; }
  // Arrived: within `arrival_radius` of the goal cell's centre (the tasks' success radius, so
  // that navigate data pass through success states of every cell).
  bool at_goal(double x, double y) const;
  double arrival_radius_ = 1.0;
  void act(double x, double y, float* action) const;

 private:
  std::shared_ptr<const Maze> maze_;
  Cell goal_;
  double goal_x_ = 0, goal_y_ = 0;
  std::vector<int> dist_;
};

}  // namespace otql::pointmaze
