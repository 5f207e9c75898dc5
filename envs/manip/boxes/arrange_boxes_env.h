// LeRobot-style `arrange-boxes` (the OTQL paper's ArrangeBoxes-v0: two boxes onto the pads of
// their colour; gym-hil's public PandaArrangeBoxes has five boxes on five pads,
// gym_hil/envs/panda_arrange_boxes_gym_env.py). gym-hil's control (robot.h Setpoint: 10 Hz,
// 4-D action Δxyz·0.025 m + an integrated gripper command, the tool down at a fixed yaw,
// noslip 5), 100 steps as gym-hil. Boxes: 4 cm, 0.1 kg (gym-hil), upright, reset as gym-hil's:
// x 0.3, y from a random permutation of gym-hil's five slots (y −0.3 … 0.3 by 0.15); pads: 10 cm
// squares fixed at (0.5, −0.15) red and (0.5, 0.15) blue (two of gym-hil's pad slots), flush with
// the table. Success (gym-hil): every box
// centre within 3 cm of its pad's centre (3-D, pad centre at z 0, so |xy| < ≈ 2.2 cm);
// sparse reward success − 1 (the paper's tasks: 0 on success, else −1).
//
// Object observation, 9 values per box (red first): position as the pinch's transform,
// quaternion wxyz, cos/sin yaw. 19 + 18 = 37 values.
#pragma once

#include <array>
#include <string>

#include "envs/manip/manip_env.h"

namespace otql::manip {

constexpr int kArrangeBoxes = 2;
constexpr double kPadTolerance = 0.03;
constexpr double kBoxStartX = 0.3;  // gym-hil's reset x
constexpr int kBoxSlots = 5;        // gym-hil's slots (its five pads' y)
constexpr double kBoxSlotY[kBoxSlots] = {-0.3, -0.15, 0.0, 0.15, 0.3};
std::array<double, 3> pad_centre(int box);
std::string arrange_boxes_mjcf();

class ArrangeBoxesEnv : public ManipEnv {
 public:
  ArrangeBoxesEnv(std::string name, MjModelPtr model, ManipOptions opt);

  int num_subtasks() const override { return 1; }  // all boxes placed: one sparse success
  int solved_from_obs(const float* obs) const override;
  // The boxes on their pads out of kArrangeBoxes (the reward stays sparse: one subtask).
  double progress_from_obs(const float* obs) const override;
  int box_qpos(int i) const { return qpos_[size_t(i)]; }
  int box_body(int i) const { return body_[size_t(i)]; }
  void box_position(int i, double pos[3]) const;
  bool box_placed(int i, double tolerance = kPadTolerance) const;
  std::string instruction() const override { return "put the red box on the red square and the blue box on the blue square"; }

 protected:
  void place_objects(std::mt19937_64& rng) override;
  void write_objects(float* out) const override;
  bool objects_in_bounds() const override;

 private:
  std::array<int, kArrangeBoxes> qpos_{}, body_{};
};

}  // namespace otql::manip
