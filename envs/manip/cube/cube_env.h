// OGBench-style cube tasks (cube-single-task1..5, cube-double-task1..5, cube-triple-task1..5;
// OGBench ogbench/manipspace/envs/cube_env.py): move one, two or three 4 cm cubes to target
// positions. A cube is solved when its centre is within 4 cm of its target (3-D, orientation
// free); reward = #solved − #cubes; episodes of 200 (single) / 500 (double) / 1000 (triple) steps.
//
// Object observation, 9 values per cube (cube order = task order): position as the pinch's
// transform, quaternion wxyz, cos/sin yaw. Single 19 + 9 = 28 values, double 37, triple 46.
#pragma once

#include <array>
#include <memory>
#include <vector>

#include "envs/manip/manip_env.h"

namespace otql::manip {

constexpr double kCubeHalf = 0.02;
constexpr double kCubeTolerance = 0.04;

struct CubeTask {
  std::vector<std::array<double, 3>> start, goal;  // per cube; start yaw is random
};
// OGBench's five tasks of each family (`cubes` 1, 2 or 3).
const std::vector<CubeTask>& cube_tasks(int cubes);
// The scene's MJCF with `cubes` cubes and their goal markers (shown, never touched).
std::string cube_mjcf(int cubes);

class CubeEnv : public ManipEnv {
 public:
  CubeEnv(std::string name, MjModelPtr model, CubeTask task, ManipOptions opt = {});

  int num_cubes() const { return int(task_.goal.size()); }
  int num_subtasks() const override { return num_cubes(); }
  int solved_from_obs(const float* obs) const override;
  const CubeTask& task() const { return task_; }
  std::string instruction() const override {
    if (num_cubes() == 1) return "move the red cube to its target";
    return num_cubes() == 2 ? "move the red and the blue cube to their targets"
                            : "move the red, the blue and the orange cube to their targets";
  }
  // Live state for oracles and data collection.
  void cube_position(int i, double pos[3]) const;
  double cube_yaw(int i) const;
  int cube_body(int i) const { return body_[size_t(i)]; }
  int cube_qpos(int i) const { return qpos_[size_t(i)]; }
  // Data collection: start poses drawn by the caller.
  void set_cube(int i, const double pos[3], double yaw);
  // Moves the goal marker of cube i (pictures; the marker has no physics).
  void set_goals(const std::vector<std::array<double, 3>>& goals);

 protected:
  void place_objects(std::mt19937_64& rng) override;
  void write_objects(float* out) const override;
  bool objects_in_bounds() const override;

 private:
  CubeTask task_;
  std::vector<int> qpos_, body_, mocap_;
};

}  // namespace otql::manip
