// LeRobot-style `open-microwave` (the OTQL paper's OpenMicrowave-v0 / MicrowaveOpen-v0; not
// public, so this scene is our own): a microwave cabinet with a door on a vertical hinge at its
// left front edge and an L-shaped vertical bar handle near the free edge. The gripper closes
// around the bar and pulls it along the door's arc. Success: door angle ≥ 60° (1.047 rad);
// sparse reward success − 1; 150 steps at 10 Hz, 4-D action (Δxyz, grip; yaw held).
// The cabinet is a mocap body (its pose lives in mjData, so each env draws its own): front face
// at x 0.30, centre y ~ U(−0.05, 0.05); the door starts at U(0, 0.1) rad.
//
// Object observation (5 values): door angle (rad), door angular velocity, handle bar centre as
// the pinch's transform ((p − [0.425, 0, 0])·10). 7 + 5 = 12 values.
#pragma once

#include <string>

#include "envs/manip/manip_env.h"

namespace otql::manip {

constexpr double kDoorOpenAngle = 1.0471975511965976;  // 60°: success
constexpr double kDoorMaxAngle = 2.0;
std::string microwave_mjcf();

class MicrowaveEnv : public ManipEnv {
 public:
  MicrowaveEnv(std::string name, MjModelPtr model, ManipOptions opt);

  int num_subtasks() const override { return 1; }
  int solved_from_obs(const float* obs) const override;
  double door_angle() const;
  // Where the handle bar's centre is with the door at angle q (world coordinates).
  void handle_at(double q, double pos[3]) const;
  int door_body() const { return door_body_; }
  void set_door(double q);  // data collection
  std::string instruction() const override { return "open the microwave door"; }

 protected:
  void place_objects(std::mt19937_64& rng) override;
  void write_objects(float* out) const override;

 private:
  int door_qpos_ = -1, door_dof_ = -1, door_body_ = -1, mocap_ = -1, handle_body_ = -1;
};

}  // namespace otql::manip
