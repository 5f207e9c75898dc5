#include "envs/manip/microwave/microwave_env.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <stdexcept>

namespace otql::manip {

namespace {
// Cabinet frame: front face at local x = 0 facing +x, y ∈ [−0.13, 0.13], z ∈ [0, 0.2].
constexpr double kFrontX = 0.30;
constexpr double kHingeX = 0.006, kHingeY = -0.13, kHingeZ = 0.1;  // left front edge
// Bar centre in the door frame: 7 cm in front of the door, so that the 2F-85's base (7.5 cm wide)
// clears the door's top edge while the fingers close around the bar.
constexpr double kBarX = 0.07, kBarY = 0.23, kBarZ = -0.04;
}  // namespace

std::string microwave_mjcf() {
  // The door swings its free edge toward +x (the robot side): hinge axis −z, q ≥ 0 opens.
  // A little hinge friction keeps it where the gripper leaves it.
  // The cabinet is 10 cm deep (x 0.2 … 0.3): deeper, its back top edge is where the UR5e's
  // shoulder and upper arm pass when the hand reaches the handle.
  const std::string objects = R"(    <body name="microwave" mocap="true" pos="0.3 0 0">
      <geom type="box" pos="-0.05 0 0.005" size="0.05 0.13 0.005" rgba="0.85 0.85 0.82 1"/>
      <geom type="box" pos="-0.05 0 0.2" size="0.05 0.13 0.005" rgba="0.85 0.85 0.82 1"/>
      <geom type="box" pos="-0.1 0 0.1" size="0.005 0.13 0.1" rgba="0.85 0.85 0.82 1"/>
      <geom type="box" pos="-0.05 -0.13 0.1" size="0.05 0.005 0.1" rgba="0.85 0.85 0.82 1"/>
      <geom type="box" pos="-0.05 0.13 0.1" size="0.05 0.005 0.1" rgba="0.85 0.85 0.82 1"/>
      <geom type="cylinder" pos="-0.05 0 0.012" size="0.045 0.002" contype="0" conaffinity="0" rgba="0.6 0.6 0.6 1"/>
      <body name="door" pos="0.006 -0.13 0.1">
        <joint name="door" type="hinge" axis="0 0 -1" limited="true" range="0 2.0" damping="0.05" frictionloss="0.02" armature="0.001"/>
        <geom name="door" type="box" pos="0.005 0.13 0" size="0.005 0.13 0.095" mass="0.3" rgba="0.2 0.22 0.25 1"/>
        <geom type="box" pos="0.011 0.1 0.01" size="0.001 0.08 0.06" contype="0" conaffinity="0" rgba="0.25 0.35 0.45 1"/>
        <body name="handle" pos="0.07 0.23 -0.04">
          <geom name="handle_bar" type="cylinder" size="0.008 0.03" mass="0.02" rgba="0.75 0.75 0.78 1"/>
          <geom name="handle_foot" type="box" pos="-0.03 0 -0.025" size="0.03 0.003 0.003" mass="0.005" rgba="0.75 0.75 0.78 1"/>
        </body>
      </body>
    </body>
)";
  return scene_mjcf({"", objects, "", 0.002, 5});  // noslip_iterations 5, as gym-hil's tasks
}

MicrowaveEnv::MicrowaveEnv(std::string name, MjModelPtr model, ManipOptions opt)
    : ManipEnv(std::move(name), model, opt, 5) {
  const mjModel* m = this->model();
  const int j = mj_name2id(m, mjOBJ_JOINT, "door"), cab = mj_name2id(m, mjOBJ_BODY, "microwave");
  door_body_ = mj_name2id(m, mjOBJ_BODY, "door");
  handle_body_ = mj_name2id(m, mjOBJ_BODY, "handle");
  if (j < 0 || cab < 0 || door_body_ < 0 || handle_body_ < 0 || m->body_mocapid[cab] < 0)
    throw std::runtime_error(this->name() + ": the model lacks the microwave");
  door_qpos_ = m->jnt_qposadr[j];
  door_dof_ = m->jnt_dofadr[j];
  mocap_ = m->body_mocapid[cab];
}

double MicrowaveEnv::door_angle() const { return mj_data()->qpos[door_qpos_]; }

void MicrowaveEnv::set_door(double q) {
  data()->qpos[door_qpos_] = q;
  data()->qvel[door_dof_] = 0;
}

void MicrowaveEnv::handle_at(double q, double pos[3]) const {
  const double* c = mj_data()->mocap_pos + 3 * mocap_;
  // Rotation by −q about z (the hinge axis is −z).
  pos[0] = c[0] + kHingeX + kBarX * std::cos(q) + kBarY * std::sin(q);
  pos[1] = c[1] + kHingeY - kBarX * std::sin(q) + kBarY * std::cos(q);
  pos[2] = c[2] + kHingeZ + kBarZ;
}

void MicrowaveEnv::place_objects(std::mt19937_64& rng) {
  std::uniform_real_distribution<double> y(-0.05, 0.05), q(0.0, 0.1);
  double* c = data()->mocap_pos + 3 * mocap_;
  c[0] = kFrontX, c[1] = y(rng), c[2] = 0;
  set_door(q(rng));
}

void MicrowaveEnv::write_objects(float* out) const {
  out[0] = float(door_angle());
  out[1] = float(mj_data()->qvel[door_dof_]);
  double h[3];
  handle_at(door_angle(), h);
  for (int k = 0; k < 3; ++k) out[2 + k] = float((h[k] - kObsCentre[k]) * kObsPosScale);
}

int MicrowaveEnv::solved_from_obs(const float* obs) const { return obs[kRobotObs] >= float(kDoorOpenAngle) ? 1 : 0; }

}  // namespace otql::manip
