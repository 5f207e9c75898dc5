#include "envs/manip/robot.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace otql::manip {

namespace {

// Servo gains. The slides carry about 1 kg; kp 3000 with damping 100 is near critical damping,
// so a 5 cm target step is ~90 % done within one 20 Hz control step. Joint damping (not an
// actuator kv, which MuJoCo 2.2 lacks) is integrated implicitly by the Euler integrator, which is
// what keeps these stiff servos stable at dt = 0.002.
constexpr double kSlideKp = 3000, kSlideDamping = 100, kSlideForce = 100;
constexpr double kYawKp = 10, kYawDamping = 0.3, kYawTorque = 5;
// Fingers: a 15 N squeeze per finger on a 4 cm cube (force-limited position servo): with friction 1
// on both pads it holds ~30 N, far above a 0.08 kg cube's weight, yet it is a contact grasp.
constexpr double kFingerKp = 1000, kFingerDamping = 10, kFingerForce = 20;

}  // namespace

std::string scene_mjcf(const SceneXml& p) {
  std::ostringstream x;
  x << R"(<mujoco model="otql-manip">
  <compiler angle="radian"/>
  <option timestep=")"
    << p.physics_dt << R"(" integrator="Euler" cone="elliptic" impratio="10"/>
  <visual><global offwidth="512" offheight="512"/><quality shadowsize="1024"/></visual>
  <default>
    <geom condim="3" friction="1 0.005 0.0001"/>
    <default class="robot"><geom contype="1" conaffinity="1" rgba="0.25 0.25 0.3 1"/></default>
    <default class="wall"><geom type="box" contype="0" conaffinity="2" group="3" rgba="0 0 0 0"/></default>
  </default>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.82 0.8 0.76" rgb2="0.72 0.7 0.66" width="256" height="256"/>
    <material name="table" texture="grid" texrepeat="8 8"/>
)" << p.assets
    << R"(  </asset>
  <worldbody>
    <light pos="0.4 0 1.5" dir="0 0 -1" directional="true" diffuse="0.7 0.7 0.7"/>
    <geom name="table" type="plane" size="1.5 1.5 0.05" material="table" contype="1" conaffinity="1"/>
    <camera name="front" pos="1.053 -0.014 0.639" xyaxes="0 1 0 -0.628 0.001 0.778"/>
    <!-- Invisible walls that only objects touch (OGBench: contype 0 / conaffinity 2). -->
    <geom class="wall" name="wall_x0" pos="0.22 0 0.1" size="0.003 0.38 0.2"/>
    <geom class="wall" name="wall_x1" pos="0.63 0 0.1" size="0.003 0.38 0.2"/>
    <geom class="wall" name="wall_y0" pos="0.425 -0.38 0.1" size="0.205 0.003 0.2"/>
    <geom class="wall" name="wall_y1" pos="0.425 0.38 0.1" size="0.205 0.003 0.2"/>
    <body name="gantry_x">
      <joint name="ee_x" type="slide" axis="1 0 0" limited="true" range="0.2 0.65" damping=")"
    << kSlideDamping << R"("/>
      <inertial pos="0 0 0" mass="0.2" diaginertia="1e-3 1e-3 1e-3"/>
      <body name="gantry_y">
        <joint name="ee_y" type="slide" axis="0 1 0" limited="true" range="-0.4 0.4" damping=")"
    << kSlideDamping << R"("/>
        <inertial pos="0 0 0" mass="0.2" diaginertia="1e-3 1e-3 1e-3"/>
        <body name="gantry_z">
          <joint name="ee_z" type="slide" axis="0 0 1" limited="true" range="0 0.4" damping=")"
    << kSlideDamping << R"("/>
          <inertial pos="0 0 0" mass="0.2" diaginertia="1e-3 1e-3 1e-3"/>
          <body name="hand" childclass="robot">
            <joint name="ee_yaw" type="hinge" axis="0 0 1" limited="true" range="-3.5 3.5" damping=")"
    << kYawDamping << R"("/>
            <inertial pos="0 0 0.06" mass="0.3" diaginertia="2e-3 2e-3 2e-3"/>
            <geom name="palm" type="box" pos="0 0 0.06" size="0.015 0.055 0.01"/>
            <geom name="wrist" type="cylinder" pos="0 0 0.1" size="0.02 0.03" contype="0" conaffinity="0"/>
            <site name="pinch" pos="0 0 0" size="0.004" rgba="1 0 0 0.6" group="3"/>
            <camera name="wrist" pos="0 0 0.11" xyaxes="0 -1 0 1 0 0" fovy="70"/>
            <body name="finger_l" pos="0 0.045 0">
              <joint name="finger_l" type="slide" axis="0 -1 0" limited="true" range="0 )"
    << kFingerTravel << R"(" damping=")" << kFingerDamping << R"("/>
              <inertial pos="0 0 0.02" mass="0.05" diaginertia="2e-5 2e-5 2e-5"/>
              <geom name="pad_l" type="box" pos="0 0 0.02" size="0.01 0.005 0.03" rgba="0.15 0.15 0.2 1"/>
            </body>
            <body name="finger_r" pos="0 -0.045 0">
              <joint name="finger_r" type="slide" axis="0 1 0" limited="true" range="0 )"
    << kFingerTravel << R"(" damping=")" << kFingerDamping << R"("/>
              <inertial pos="0 0 0.02" mass="0.05" diaginertia="2e-5 2e-5 2e-5"/>
              <geom name="pad_r" type="box" pos="0 0 0.02" size="0.01 0.005 0.03" rgba="0.15 0.15 0.2 1"/>
            </body>
          </body>
        </body>
      </body>
    </body>
)" << p.objects
    << R"(  </worldbody>
  <contact><exclude body1="finger_l" body2="finger_r"/></contact>
  <actuator>
    <position name="ee_x" joint="ee_x" kp=")"
    << kSlideKp << R"(" ctrllimited="true" ctrlrange="0.2 0.65" forcelimited="true" forcerange="-)" << kSlideForce
    << " " << kSlideForce << R"("/>
    <position name="ee_y" joint="ee_y" kp=")"
    << kSlideKp << R"(" ctrllimited="true" ctrlrange="-0.4 0.4" forcelimited="true" forcerange="-)" << kSlideForce
    << " " << kSlideForce << R"("/>
    <position name="ee_z" joint="ee_z" kp=")"
    << kSlideKp << R"(" ctrllimited="true" ctrlrange="0 0.4" forcelimited="true" forcerange="-)" << kSlideForce << " "
    << kSlideForce << R"("/>
    <position name="ee_yaw" joint="ee_yaw" kp=")"
    << kYawKp << R"(" ctrllimited="true" ctrlrange="-3.5 3.5" forcelimited="true" forcerange="-)" << kYawTorque << " "
    << kYawTorque << R"("/>
    <position name="finger_l" joint="finger_l" kp=")"
    << kFingerKp << R"(" ctrllimited="true" ctrlrange="0 )" << kFingerTravel
    << R"(" forcelimited="true" forcerange="-)" << kFingerForce << " " << kFingerForce << R"("/>
    <position name="finger_r" joint="finger_r" kp=")"
    << kFingerKp << R"(" ctrllimited="true" ctrlrange="0 )" << kFingerTravel
    << R"(" forcelimited="true" forcerange="-)" << kFingerForce << " " << kFingerForce << R"("/>
  </actuator>
)" << p.extra
    << "</mujoco>\n";
  return x.str();
}

RobotIds robot_ids(const mjModel* m) {
  RobotIds ids;
  const auto joint = [&](const char* name) {
    const int j = mj_name2id(m, mjOBJ_JOINT, name);
    if (j < 0) throw std::runtime_error(std::string("manip scene: missing joint '") + name + "'");
    return j;
  };
  const auto actuator = [&](const char* name) {
    const int a = mj_name2id(m, mjOBJ_ACTUATOR, name);
    if (a < 0) throw std::runtime_error(std::string("manip scene: missing actuator '") + name + "'");
    return a;
  };
  const int jx = joint("ee_x");
  ids.qpos_ee = m->jnt_qposadr[jx];
  ids.dof_ee = m->jnt_dofadr[jx];
  for (int k = 1; k < 4; ++k) {
    const char* names[4] = {"ee_x", "ee_y", "ee_z", "ee_yaw"};
    if (m->jnt_qposadr[joint(names[k])] != ids.qpos_ee + k || m->jnt_dofadr[joint(names[k])] != ids.dof_ee + k)
      throw std::runtime_error("manip scene: the wrist joints are not consecutive");
    if (actuator(names[k]) != actuator("ee_x") + k)
      throw std::runtime_error("manip scene: the wrist servos are not consecutive");
  }
  ids.act_ee = actuator("ee_x");
  const char* fingers[2] = {"finger_l", "finger_r"};
  for (int k = 0; k < 2; ++k) {
    const int j = joint(fingers[k]);
    ids.qpos_finger[k] = m->jnt_qposadr[j];
    ids.dof_finger[k] = m->jnt_dofadr[j];
    ids.act_finger[k] = actuator(fingers[k]);
    ids.body_pad[k] = mj_name2id(m, mjOBJ_BODY, fingers[k]);
  }
  ids.site_pinch = mj_name2id(m, mjOBJ_SITE, "pinch");
  if (ids.site_pinch < 0) throw std::runtime_error("manip scene: missing site 'pinch'");
  const int zbody = mj_name2id(m, mjOBJ_BODY, "gantry_z");
  ids.gravity_comp = m->body_subtreemass[zbody] * -m->opt.gravity[2];
  return ids;
}

RobotState read_robot(const mjModel* m, const mjData* d, const RobotIds& ids) {
  (void)m;
  RobotState s{};
  for (int k = 0; k < 3; ++k) s.pos[k] = d->qpos[ids.qpos_ee + k];
  s.yaw = d->qpos[ids.qpos_ee + 3];
  s.opening = 0.5 * (d->qpos[ids.qpos_finger[0]] + d->qpos[ids.qpos_finger[1]]) / kFingerTravel;
  s.opening_vel = 0.5 * (d->qvel[ids.dof_finger[0]] + d->qvel[ids.dof_finger[1]]) / kFingerTravel;
  return s;
}

void apply_action(const mjModel* m, mjData* d, const RobotIds& ids, const double a[5], bool yaw_action) {
  const RobotState s = read_robot(m, d, ids);
  for (int k = 0; k < 3; ++k)
    d->ctrl[ids.act_ee + k] = std::clamp(s.pos[k] + kMaxStep * a[k], kWorkLow[k], kWorkHigh[k]);
  // 4-D tasks keep the yaw servo's previous target (no drift from re-reading a lagging joint).
  if (yaw_action) d->ctrl[ids.act_ee + 3] = std::clamp(s.yaw + kMaxYawStep * a[3], -kYawLimit, kYawLimit);
  const double grip = std::clamp(s.opening + kMaxGripStep * a[4], 0.0, 1.0);
  for (int k = 0; k < 2; ++k) d->ctrl[ids.act_finger[k]] = grip * kFingerTravel;
  // Gravity compensation of the z slide (MuJoCo 2.2 has no gravcomp attribute): a constant
  // force equal to the carried weight, so the servo has no steady-state sag.
  d->qfrc_applied[ids.dof_ee + 2] = ids.gravity_comp;
}

void place_robot(const mjModel* m, mjData* d, const RobotIds& ids, const double pos[3], double yaw) {
  (void)m;
  for (int k = 0; k < 3; ++k) d->qpos[ids.qpos_ee + k] = pos[k], d->ctrl[ids.act_ee + k] = pos[k];
  d->qpos[ids.qpos_ee + 3] = yaw, d->ctrl[ids.act_ee + 3] = yaw;
  for (int k = 0; k < 4; ++k) d->qvel[ids.dof_ee + k] = 0;
  for (int k = 0; k < 2; ++k) {
    d->qpos[ids.qpos_finger[k]] = 0, d->qvel[ids.dof_finger[k]] = 0;
    d->ctrl[ids.act_finger[k]] = 0;
  }
  d->qfrc_applied[ids.dof_ee + 2] = ids.gravity_comp;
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
