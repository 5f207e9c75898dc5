#include "envs/manip/robot/robot.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

namespace otql::manip {

namespace {

constexpr double kPi = 3.14159265358979323846;

// R_target = Rz(yaw)·Rx(π): OGBench's "effector down" rotation, quaternion (0, 1, 0, 0) (env:64).
void down_quat(double yaw, double q[4]) {
  const double c = std::cos(yaw / 2), s = std::sin(yaw / 2);
  const double rz[4] = {c, 0, 0, s}, down[4] = {0, 1, 0, 0};
  mju_mulQuat(q, rz, down);
}

}  // namespace

RobotIds robot_ids(const mjModel* m) {
  RobotIds ids;
  const auto find = [&](mjtObj type, const char* name, const char* what) {
    const int id = mj_name2id(m, type, name);
    if (id < 0) throw std::runtime_error(std::string("manip scene: missing ") + what + " '" + name + "'");
    return id;
  };
  const char* joints[kArmJoints] = {"shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3"};
  const int j0 = find(mjOBJ_JOINT, joints[0], "joint"), a0 = find(mjOBJ_ACTUATOR, joints[0], "actuator");
  ids.qpos_arm = m->jnt_qposadr[j0], ids.dof_arm = m->jnt_dofadr[j0], ids.act_arm = a0;
  for (int k = 1; k < kArmJoints; ++k) {
    const int j = find(mjOBJ_JOINT, joints[k], "joint");
    if (m->jnt_qposadr[j] != ids.qpos_arm + k || m->jnt_dofadr[j] != ids.dof_arm + k ||
        find(mjOBJ_ACTUATOR, joints[k], "actuator") != a0 + k)
      throw std::runtime_error("manip scene: the arm's joints or servos are not consecutive");
  }
  const int drv = find(mjOBJ_JOINT, "right_driver_joint", "joint");
  ids.qpos_driver = m->jnt_qposadr[drv], ids.dof_driver = m->jnt_dofadr[drv];
  ids.act_grip = find(mjOBJ_ACTUATOR, "fingers_actuator", "actuator");
  ids.body_pad[0] = find(mjOBJ_BODY, "left_pad", "body");
  ids.body_pad[1] = find(mjOBJ_BODY, "right_pad", "body");
  ids.site_pinch = find(mjOBJ_SITE, "pinch", "site");
  ids.site_attach = find(mjOBJ_SITE, "attachment_site", "site");
  // T_pa from the model's reference pose (rigid: any pose gives the same transform).
  MjDataPtr d = make_data(m);
  mj_kinematics(m, d.get());
  const double* pp = d->site_xpos + 3 * ids.site_pinch;
  const double* pa = d->site_xpos + 3 * ids.site_attach;
  double qp[4], qa[4], qp_inv[4], diff[3] = {pa[0] - pp[0], pa[1] - pp[1], pa[2] - pp[2]};
  mju_mat2Quat(qp, d->site_xmat + 9 * ids.site_pinch);
  mju_mat2Quat(qa, d->site_xmat + 9 * ids.site_attach);
  mju_negQuat(qp_inv, qp);
  mju_mulQuat(ids.pa_quat, qp_inv, qa);
  mju_rotVecQuat(ids.pa_pos, diff, qp_inv);
  return ids;
}

RobotState read_robot(const mjModel* m, const mjData* d, const RobotIds& ids) {
  (void)m;
  RobotState s{};
  for (int k = 0; k < 3; ++k) s.pos[k] = d->site_xpos[3 * ids.site_pinch + k];
  const double* R = d->site_xmat + 9 * ids.site_pinch;
  s.yaw = std::atan2(R[3], R[0]);  // = SO3.compute_yaw_radians of the site's rotation
  s.opening = std::clamp(d->qpos[ids.qpos_driver] / kDriverClosed, 0.0, 1.0);
  s.opening_vel = d->qvel[ids.dof_driver] / kDriverClosed;
  return s;
}

double gripper_contact(const mjData* d, const RobotIds& ids) {
  const double* f = d->cfrc_ext + 6 * ids.body_pad[1];
  double n = 0;
  for (int k = 0; k < 6; ++k) n += f[k] * f[k];
  return std::clamp(std::sqrt(n) / kContactScale, 0.0, 1.0);
}

void attachment_target(const RobotIds& ids, const double pinch[3], double yaw, double pos[3], double quat[4]) {
  double qt[4], off[3];
  down_quat(yaw, qt);
  mju_mulQuat(quat, qt, ids.pa_quat);
  mju_rotVecQuat(off, ids.pa_pos, qt);
  for (int k = 0; k < 3; ++k) pos[k] = pinch[k] + off[k];
}

IkResult apply_action(const mjModel* m, mjData* d, const RobotIds& ids, DiffIk& ik, const double a[5], bool yaw_action) {
  const RobotState s = read_robot(m, d, ids);
  double pinch[3];
  for (int k = 0; k < 3; ++k) pinch[k] = std::clamp(s.pos[k] + kActionScale[k] * a[k], kWorkLow[k], kWorkHigh[k]);
  // yaw = compute_yaw(Rz(Δ)·Rz(yaw)·down⁻¹), then clipped to ±π (env:316-327): the sum wrapped to (−π, π].
  const double y = s.yaw + (yaw_action ? kActionScale[3] * a[3] : 0.0);
  const double yaw = std::clamp(std::atan2(std::sin(y), std::cos(y)), -kPi, kPi);
  const double grip = std::clamp(s.opening + kActionScale[4] * a[4], 0.0, 1.0);
  double pos[3], quat[4], q[kArmJoints];
  attachment_target(ids, pinch, yaw, pos, quat);
  const IkResult r = ik.solve(pos, quat, d->qpos + ids.qpos_arm, q);
  for (int k = 0; k < kArmJoints; ++k) d->ctrl[ids.act_arm + k] = q[k];
  d->ctrl[ids.act_grip] = kGripCtrlMax * grip;
  return r;
}

IkResult place_robot(const mjModel* m, mjData* d, const RobotIds& ids, DiffIk& ik, const double pos[3], double yaw) {
  (void)m;
  double tp[3], tq[4], q[kArmJoints];
  attachment_target(ids, pos, yaw, tp, tq);
  const IkResult r = ik.solve(tp, tq, kHomeQ, q);
  for (int k = 0; k < kArmJoints; ++k) {
    d->qpos[ids.qpos_arm + k] = q[k], d->qvel[ids.dof_arm + k] = 0;
    d->ctrl[ids.act_arm + k] = q[k];
  }
  d->ctrl[ids.act_grip] = 0;
  return r;
}

IkResult apply_setpoint_action(const mjModel* m, mjData* d, const RobotIds& ids, DiffIk& ik, Setpoint& sp,
                               const double a[4]) {
  (void)m;
  for (int k = 0; k < 3; ++k) sp.pos[k] = std::clamp(sp.pos[k] + kHilStep * a[k], kHilLow[k], kHilHigh[k]);
  sp.grip = std::clamp(sp.grip + a[3], 0.0, 1.0);
  double pos[3], quat[4], q[kArmJoints];
  attachment_target(ids, sp.pos, sp.yaw, pos, quat);
  const IkResult r = ik.solve(pos, quat, d->qpos + ids.qpos_arm, q);
  for (int k = 0; k < kArmJoints; ++k) sp.target[k] = q[k];  // the arm's ctrl follows (filter_servo_targets)
  d->ctrl[ids.act_grip] = kGripCtrlMax * sp.grip;
  return r;
}

void filter_servo_targets(mjData* d, const RobotIds& ids, Setpoint& sp, double dt) {
  for (int k = 0; k < kArmJoints; ++k) {
    double& c = d->ctrl[ids.act_arm + k];
    sp.servo_vel[k] += dt * (kHilKp * (sp.target[k] - c) - kHilKd * sp.servo_vel[k]);
    c += dt * sp.servo_vel[k];
  }
}

void compensate_arm_bias(const mjModel* m, mjData* d, const RobotIds& ids) {
  (void)m;
  for (int k = 0; k < kArmJoints; ++k) d->qfrc_applied[ids.dof_arm + k] = d->qfrc_bias[ids.dof_arm + k];
}

bool finger_touches(const mjModel* m, const mjData* d, const RobotIds& ids, int body) {
  for (int c = 0; c < d->ncon; ++c) {
    const int b1 = m->geom_bodyid[d->contact[c].geom1], b2 = m->geom_bodyid[d->contact[c].geom2];
    for (int k = 0; k < 2; ++k)
      if ((b1 == ids.body_pad[k] && b2 == body) || (b2 == ids.body_pad[k] && b1 == body)) return true;
  }
  return false;
}

}  // namespace otql::manip
