// The manipulation suite's robot: a Cartesian gantry wrist with a parallel-jaw gripper on a
// table. Three slide joints (x, y, z) and a yaw hinge carry the hand; each is a position servo,
// so the end-effector is position-controlled in Cartesian space without IK. Two finger slide
// joints close symmetrically under force-limited position actuators, so a grasp holds an
// object only through contact forces and friction. OGBench's UR5e + Robotiq (see
// ../shared/manipulation-reference.md) is replaced by this model; its action interface, action
// scales, workspace box and observation transforms are kept (README: manipulation deviations).
//
// Units: m, rad, kg, s; world frame z up, table top (a floor plane) at z = 0.
#pragma once

#include <string>

struct mjModel_;
struct mjData_;

namespace otql::manip {

// Action: (Δx, Δy, Δz, Δyaw, Δgrip) in [−1, 1]; 4-D tasks drop Δyaw.
constexpr double kMaxStep = 0.05;     // m per control step at |a| = 1 (OGBench 0.05)
constexpr double kMaxYawStep = 0.3;   // rad per control step (OGBench 0.3)
constexpr double kMaxGripStep = 1.0;  // opening fraction per control step (OGBench 1.0)
// Workspace box of the pinch point (OGBench manipspace_env.py).
constexpr double kWorkLow[3] = {0.25, -0.35, 0.02}, kWorkHigh[3] = {0.60, 0.35, 0.35};
constexpr double kYawLimit = 3.14159265358979323846;  // yaw targets are clipped to ±π (a hinge cannot wrap)
constexpr double kFingerTravel = 0.035;  // finger slide range [0, travel]; 0 open
constexpr double kFingerReach = 0.01;    // fingertips reach this far below the pinch point
// Observation transform of positions (OGBench): (p − centre)·10.
constexpr double kObsCentre[3] = {0.425, 0.0, 0.0};
constexpr double kObsPosScale = 10.0;

// MJCF text: <option>, <visual>, defaults, the table, the walls, lights, the two cameras and
// the robot, around `assets`, `objects` (worldbody children) and `extra` (equality/contact/...
// sections). `physics_dt` is the MuJoCo timestep.
struct SceneXml {
  std::string assets, objects, extra;
  double physics_dt = 0.002;
};
std::string scene_mjcf(const SceneXml& parts);

// Indices of the robot's joints and actuators in a compiled scene.
struct RobotIds {
  int qpos_ee = -1;      // first of x, y, z, yaw (consecutive)
  int dof_ee = -1;
  int qpos_finger[2] = {-1, -1};
  int dof_finger[2] = {-1, -1};
  int act_ee = -1;       // first of x, y, z, yaw servos (consecutive)
  int act_finger[2] = {-1, -1};
  int body_pad[2] = {-1, -1};  // finger bodies (contact tests)
  int site_pinch = -1;
  double gravity_comp = 0;     // N on the z slide: the weight of everything it carries
};
RobotIds robot_ids(const mjModel_* m);  // throws std::runtime_error if a part is missing

// Robot state read from mjData.
struct RobotState {
  double pos[3];   // pinch point
  double yaw;
  double opening;  // 0 open … 1 closed (finger travel fraction)
  double opening_vel;
};
RobotState read_robot(const mjModel_* m, const mjData_* d, const RobotIds& ids);

// Sets the servo targets for one control step from a clipped action (OGBench's convention:
// deltas are added to the *measured* pinch position, yaw and opening) and the gravity
// compensation force. `yaw_action` false: the yaw target is the current one (4-D actions).
void apply_action(const mjModel_* m, mjData_* d, const RobotIds& ids, const double a[5], bool yaw_action);

// Places the hand at `pos`/`yaw` with the fingers open, at rest, servos holding there.
void place_robot(const mjModel_* m, mjData_* d, const RobotIds& ids, const double pos[3], double yaw);

// True when a finger touches the body `body` (for the oracle and the grasp tests).
bool finger_touches(const mjModel_* m, const mjData_* d, const RobotIds& ids, int body);

}  // namespace otql::manip
