// A single-task point maze as OGBench's single-task envs (pointmaze-<maze>-navigate-singletask-
// task<k>-v0, OGBench >= 1.2.0): reach the goal cell from the start cell. Each control step adds
// 0.2·action to the position, zeroes the velocity and runs 5 RK4 physics steps of 0.02 s (10 Hz
// control), so contacts push the point back out of walls. Observation: the 2-D position. The
// start gets uniform ±1 noise per axis; the goal is the goal cell's centre (no goal noise).
// Success: within 1.0 of the goal, judged on the state BEFORE the step ("pre" timing), so that
// reward = success − 1, the terminal and the episode end of an online transition are exactly
// what the offline relabelling (otql/data/dataset.h) gives the same (s, a, s′).
#pragma once

#include <memory>
#include <random>

#include "envs/env.h"
#include "envs/mujoco_model.h"
#include "envs/pointmaze/maze.h"

namespace otql::pointmaze {

struct PointMazeOptions {
  double start_noise = 1.0;     // uniform ±noise per axis on the start position
  double goal_noise = 0.0;      // uniform ±noise per axis on the goal (OGBench single-task: none)
  double goal_tolerance = 1.0;
  int max_steps = 1000;
  double action_scale = 0.2;
  int physics_steps = 5;
  double point_radius = 0.7;  // OGBench point.xml
  // Skip mj_step when the point is strictly clear of every wall (see physics_step): the
  // result is the same to the bit (tested with this model), at a fraction of the cost.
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
  double control_hz() const override;
  void reset(uint64_t seed, float* obs) override;
  StepResult step(const float* action, float* obs) override;

  const Maze& maze() const { return *maze_; }
  Cell goal_cell() const { return goal_; }
  bool is_success(double x, double y) const;  // against this episode's goal
  bool success_from_obs(const float* obs) const override;  // against the goal cell's centre (relabelling)
  std::vector<double> get_state() const override;
  void set_state(const std::vector<double>& state) override;
  void goal_position(double& x, double& y) const { x = goal_x_, y = goal_y_; }
  // Dynamics only (no reward, no time limit): for dataset collection.
  void reset_to(double x, double y);
  bool physics_step(const float* action);  // false if the simulator became unstable
  const mjData* data() const { return data_.get(); }  // qpos, qvel, time (poses may be stale)
  const mjModel* mj_model() const override { return model_.get(); }
  const mjData* mj_data() const override { return data_.get(); }
  int64_t skipped_steps() const { return skipped_; }  // control steps that needed no mj_step
  // Turns the contact-free shortcut (PointMazeOptions::skip_contact_free) on or off, e.g. so
  // that `otql bench env contact_free_shortcut=false` times raw MuJoCo stepping.
  void set_skip_contact_free(bool on) { opt_.skip_contact_free = on; }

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

// The navigate-style BFS oracle (OGBench maze.py): heads for the centre of the neighbouring
// cell with a strictly smaller BFS distance to the goal cell (ties: up, left, down, right),
// inside the goal cell for its centre; action d / (‖d‖ + 1e−6). Noise is the caller's business.
class MazeExpert {
 public:
  explicit MazeExpert(std::shared_ptr<const Maze> maze);
  void set_goal(const Cell& goal);  // heads for the goal cell's centre
  const Cell& goal() const { return goal_; }
  void act(double x, double y, float* action) const;

 private:
  std::shared_ptr<const Maze> maze_;
  Cell goal_;
  double goal_x_ = 0, goal_y_ = 0;
  std::vector<int> dist_;
};

}  // namespace otql::pointmaze
