// A closed-loop pick-and-place skill for the gantry gripper (the scripted experts of the cube
// and box tasks; OGBench oracles/markov cube phases): above the object -> descend -> close until
// the fingers stop on it -> lift -> carry above the target -> lower -> open -> rise. It reads
// the simulator state each step (an oracle is privileged), so noise added to its actions is
// corrected on the next step; a dropped object sends it back to the approach.
#pragma once

#include <array>

#include "envs/manip/manip_env.h"

namespace otql::manip {

class PickPlace {
 public:
  // `body_qpos`: qpos address of the object's free joint; `yaw_symmetry`: the object's
  // rotational symmetry about z (π/2 for a cube); `object_body` for contact tests.
  PickPlace(ManipEnv& env, int body_qpos, int object_body, double yaw_symmetry = 1.5707963267948966);
  void start(const std::array<double, 3>& target);  // a new subtask: the object's centre goes to target
  // Travel height of the pinch (default 0.2 m; OGBench's markov cube oracle: 0.18 above, rise
  // to 0.16+) and how far above the object it stops before descending (default 0.12 m).
  void set_heights(double carry_z, double approach) { carry_z_ = carry_z, approach_ = approach; }
  bool done() const { return phase_ == Phase::Done; }
  int steps() const { return steps_; }
  // The next action (5-D: Δxyz, Δyaw, Δgrip in [−1, 1]).
  void act(double a[5]);

  enum class Phase { Above, Descend, Close, Lift, Carry, Lower, Open, Rise, Done };
  Phase phase() const { return phase_; }

 private:
  void object_position(double p[3]) const;
  ManipEnv& env_;
  int qpos_, body_;
  double symmetry_;
  std::array<double, 3> target_{};
  Phase phase_ = Phase::Done;
  int phase_steps_ = 0, steps_ = 0;
  double hold_yaw_ = 0;
  std::array<double, 3> hold_pos_{};  // where the Open phase holds the pinch
  double carry_z_ = 0.20, approach_ = 0.12;
};

// The proportional action that moves the pinch toward `target` and the yaw toward `yaw`.
void servo_action(const RobotState& s, const double target[3], double yaw, double a[5]);
// Holds the hand where it is, the gripper commanded to `grip` (−1 open, +1 closed).
void hold_still(const RobotState& s, double grip, double a[5]);

}  // namespace otql::manip
