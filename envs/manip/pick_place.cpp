#include "envs/manip/pick_place.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>

namespace otql::manip {

namespace {
constexpr double kPi = 3.14159265358979323846;
constexpr double kXyTol = 0.008, kZTol = 0.008;

double wrap(double x) { return std::remainder(x, 2 * kPi); }

// The hand yaw nearest to `current` that aligns the fingers with an object of yaw `obj` and
// rotational symmetry `sym`, within the hinge's ±π.
double aligned_yaw(double obj, double sym, double current) {
  double best = current, best_d = 1e9;
  for (int k = -8; k <= 8; ++k) {
    const double y = wrap(obj + k * sym);
    if (std::abs(y) > kPi - 0.05) continue;
    const double d = std::abs(y - current);
    if (d < best_d) best_d = d, best = y;
  }
  return best;
}
}  // namespace

void servo_action(const RobotState& s, const double target[3], double yaw, double a[5]) {
  for (int k = 0; k < 3; ++k) a[k] = std::clamp((target[k] - s.pos[k]) / s.step, -1.0, 1.0);
  a[3] = std::clamp((yaw - s.yaw) / kMaxYawStep, -1.0, 1.0);
}

void hold_still(const RobotState& s, double grip, double a[5]) {
  servo_action(s, s.pos, s.yaw, a);
  a[4] = grip;
}

PickPlace::PickPlace(ManipEnv& env, int body_qpos, int object_body, double yaw_symmetry)
    : env_(env), qpos_(body_qpos), body_(object_body), symmetry_(yaw_symmetry) {}

void PickPlace::object_position(double p[3]) const {
  for (int k = 0; k < 3; ++k) p[k] = env_.mj_data()->qpos[qpos_ + k];
}

void PickPlace::start(const std::array<double, 3>& target) {
  target_ = target;
  phase_ = Phase::Above;
  phase_steps_ = 0;
  steps_ = 0;
}

void PickPlace::act(double a[5]) {
  const RobotState s = env_.robot_state();
  // Arrival of the hand is judged at the commanded pose: under gym-hil's control the setpoint,
  // which the hand follows with gym-hil's lag (kd/kp ≈ 0.14 s; 0.18 s at full speed in a traced
  // episode; robot.h); the closing gripper and the next phase's first steps give it that time.
  // Under OGBench's control c = s.
  const RobotState c = env_.control_state();
  // gym-hil's 100-step task has no time for OGBench's margins: the object is let go 1 cm above
  // its target, and the hand rises as soon as the fingers clear a 4 cm box.
  const bool hil = env_.options().control == ManipOptions::Control::GymHil;
  const double release_dz = hil ? 0.01 : 0.005, opened = hil ? 0.3 : 0.1;
  const double descend_xy = hil ? kHilStep : kXyTol;  // hil: the descent starts one step early in xy
  double obj[3];
  object_position(obj);
  const double obj_yaw = quat_yaw(env_.mj_data()->qpos + qpos_ + 3);
  const bool touching = finger_touches(env_.mj_model(), env_.mj_data(), env_.robot(), body_);
  const auto next = [&](Phase p) { phase_ = p, phase_steps_ = 0; };
  ++steps_, ++phase_steps_;
  double tgt[3] = {s.pos[0], s.pos[1], s.pos[2]};
  double yaw = s.yaw, grip = -1;
  // A dropped object (held phases without contact, or it fell while lifted) restarts the pick.
  if ((phase_ == Phase::Lift || phase_ == Phase::Carry || phase_ == Phase::Lower) && !touching) next(Phase::Above);
  switch (phase_) {
    case Phase::Above: {
      yaw = aligned_yaw(obj_yaw, symmetry_, s.yaw);
      tgt[0] = obj[0], tgt[1] = obj[1], tgt[2] = std::min(obj[2] + approach_, kWorkHigh[2]);
      const bool xy_ok = std::hypot(c.pos[0] - obj[0], c.pos[1] - obj[1]) < descend_xy;
      // 4-D tasks cannot turn the hand: the fingers close on the object as they find it.
      const bool yaw_ok = !env_.options().yaw_action || std::abs(s.yaw - yaw) < 0.05;
      if (xy_ok && yaw_ok && s.opening < 0.15) next(Phase::Descend);
      break;
    }
    case Phase::Descend:
      yaw = aligned_yaw(obj_yaw, symmetry_, s.yaw);
      tgt[0] = obj[0], tgt[1] = obj[1], tgt[2] = obj[2];
      if (std::abs(c.pos[2] - obj[2]) < kZTol) next(Phase::Close);
      else if (std::hypot(c.pos[0] - obj[0], c.pos[1] - obj[1]) > std::max(3 * kXyTol, descend_xy)) next(Phase::Above);
      break;
    case Phase::Close:
      tgt[0] = obj[0], tgt[1] = obj[1], tgt[2] = obj[2];
      grip = 1;
      // Closed on the object: both fingers stopped against it.
      if (phase_steps_ >= 3 && touching && std::abs(s.opening_vel) < 0.2) next(Phase::Lift);
      else if (phase_steps_ > 12 || s.opening > 0.95) next(Phase::Above);  // closed on nothing
      hold_yaw_ = s.yaw;
      break;
    case Phase::Lift:
      grip = 1, yaw = hold_yaw_;
      tgt[2] = std::max(carry_z_, target_[2] + approach_);
      if (c.pos[2] > tgt[2] - 0.04) next(Phase::Carry);
      break;
    case Phase::Carry: {
      grip = 1, yaw = hold_yaw_;
      // Move the pinch so that the object (not the pinch) lands above the target.
      tgt[0] = s.pos[0] + target_[0] - obj[0], tgt[1] = s.pos[1] + target_[1] - obj[1];
      tgt[2] = std::max(carry_z_, target_[2] + approach_);
      // Where the held object comes to rest once the hand reaches the commanded pose (the object
      // itself under OGBench's control, where c = s).
      const double rest[2] = {obj[0] + c.pos[0] - s.pos[0], obj[1] + c.pos[1] - s.pos[1]};
      if (std::hypot(rest[0] - target_[0], rest[1] - target_[1]) < kXyTol) next(Phase::Lower);
      break;
    }
    case Phase::Lower:
      grip = 1, yaw = hold_yaw_;
      tgt[0] = s.pos[0] + target_[0] - obj[0], tgt[1] = s.pos[1] + target_[1] - obj[1];
      tgt[2] = s.pos[2] + target_[2] - obj[2];
      if (std::abs(obj[2] - target_[2]) < release_dz || phase_steps_ > 30) next(Phase::Open);
      break;
    case Phase::Open:
      // Hold where the object was set down: OGBench's arm has no gravity compensation, so a zero
      // action lets it sink (it would press the fingers into what is below them).
      grip = -1, yaw = hold_yaw_;
      if (phase_steps_ == 1) hold_pos_ = {s.pos[0], s.pos[1], s.pos[2]};
      tgt[0] = hold_pos_[0], tgt[1] = hold_pos_[1], tgt[2] = hold_pos_[2];
      if (s.opening < opened || phase_steps_ > 20) next(Phase::Rise);
      break;
    case Phase::Rise:
      grip = -1;
      tgt[2] = carry_z_;
      if (c.pos[2] > std::min(obj[2] + 0.08, carry_z_ - 0.01)) next(Phase::Done);
      break;
    case Phase::Done:
      grip = -1;
      break;
  }
  servo_action(c, tgt, yaw, a);
  a[4] = grip;
}

}  // namespace otql::manip
