// The manipulation suite's robot: OGBench's UR5e arm with a Robotiq 2F-85 gripper (robot/mjcf.h)
// under OGBench's end-effector controller (ogbench/manipspace/envs/manipspace_env.py, "env:N"
// below): a 5-D action in [−1, 1] scaled by ±[0.05, 0.05, 0.05, 0.3, 1.0] (env:117-119) is added to
// the *measured* pinch position, pinch yaw and gripper opening (env:305-331); the position is
// clipped to the workspace box, the tool points down, damped-least-squares IK (robot/ik.h) turns
// the attachment site's pose into the arm servos' setpoints, and the gripper's setpoint is
// 255·opening (env:333-345).
//
// Units: m, rad, kg, s; world frame z up, table top at z = 0.
#pragma once

#include "envs/manip/robot/ik.h"
#include "envs/manip/robot/mjcf.h"

struct mjModel_;
struct mjData_;

namespace otql::manip {

constexpr int kArmJoints = 6;
// Action scales (env:117): Δx, Δy, Δz (m), Δyaw (rad), Δopening per control step at |a| = 1.
constexpr double kActionScale[5] = {0.05, 0.05, 0.05, 0.3, 1.0};
constexpr double kMaxStep = 0.05, kMaxYawStep = 0.3, kMaxGripStep = 1.0;
// Workspace box of the pinch target (env:65).
constexpr double kWorkLow[3] = {0.25, -0.35, 0.02}, kWorkHigh[3] = {0.60, 0.35, 0.35};
// Home joints (env:63), the IK's start at reset (env:290).
constexpr double kHomeQ[kArmJoints] = {-1.5707963267948966, -1.5707963267948966, 1.5707963267948966,
                                       -1.5707963267948966, -1.5707963267948966, 0.0};
constexpr double kDriverClosed = 0.8;  // opening = clip(right driver q / 0.8, 0, 1) (env:311)
constexpr double kGripCtrlMax = 255;   // gripper ctrl = 255·target opening (env:345)
// The 2F-85's pads reach this far below the pinch site when the fingers are half closed
// (distal pad centre −6 mm at ctrl 128, pad half-height 9.4 mm; ../shared §10 †): where a closed
// hand pressing a button touches it first.
constexpr double kFingerReach = 0.015;
// … and this far when closed (distal pad centre −8.3 mm at ctrl 255, † ../shared §10; pad half-height 9.375 mm).
constexpr double kClosedFingerReach = 0.0177;
// Observation transforms (env:385-395): positions (p − [0.425, 0, 0])·10, opening·3, contact =
// clip(‖right pad's cfrc_ext‖/50, 0, 1).
constexpr double kObsCentre[3] = {0.425, 0.0, 0.0};
constexpr double kObsPosScale = 10.0, kObsGripScale = 3.0, kContactScale = 50.0;

// Indices of the robot's parts in a compiled scene, and the fixed pinch → attachment transform.
struct RobotIds {
  int qpos_arm = -1, dof_arm = -1, act_arm = -1;  // first of six, consecutive
  int qpos_driver = -1, dof_driver = -1;          // right driver (the opening)
  int act_grip = -1;
  int body_pad[2] = {-1, -1};  // left, right pad bodies (contact tests; the right one's force is observed)
  int site_pinch = -1, site_attach = -1;
  double pa_pos[3] = {0, 0, 0}, pa_quat[4] = {1, 0, 0, 0};  // T_pa (env:230-239): attachment in the pinch frame
};
RobotIds robot_ids(const mjModel_* m);  // throws std::runtime_error if a part is missing

// Robot state read from mjData (OGBench's proprio/ entries, env:364-377).
struct RobotState {
  double pos[3];      // pinch site
  double yaw;         // of the pinch frame (ZYX yaw, lie SO3.compute_yaw_radians)
  double opening;     // 0 open … 1 closed
  double opening_vel; // right driver's q̇ / 0.8
  double step = kMaxStep;  // m the pinch target moves per control step at |a| = 1 (gym-hil's control: 0.025)
};
RobotState read_robot(const mjModel_* m, const mjData_* d, const RobotIds& ids);
// clip(‖cfrc_ext of the right pad‖ / 50, 0, 1); needs mj_rnePostConstraint after the step.
double gripper_contact(const mjData_* d, const RobotIds& ids);

// The pinch pose → the attachment site's target (T_wa = T_wp·T_pa), tool pointing down.
void attachment_target(const RobotIds& ids, const double pinch[3], double yaw, double pos[3], double quat[4]);

// Sets the servo targets for one control step from a clipped action (OGBench's set_control).
// `yaw_action` false: Δyaw = 0 (4-D actions).
IkResult apply_action(const mjModel_* m, mjData_* d, const RobotIds& ids, DiffIk& ik, const double a[5], bool yaw_action);

// OGBench's initialize_arm (env:282-297): IK from the home joints to the pinch at `pos` with
// `yaw`, the arm set there at rest with its servos holding, the gripper open.
IkResult place_robot(const mjModel_* m, mjData_* d, const RobotIds& ids, DiffIk& ik, const double pos[3], double yaw);

// gym-hil's end-effector control (the online tasks; gym_hil/envs/, wrappers/, ../shared §6, §8):
// the 4-D action (Δx, Δy, Δz, grip) moves an integrated pinch setpoint by Δ·0.025 m, clipped to
// gym-hil's mocap box; the grip value is added to the gripper command (a fraction of 255,
// clipped to [0, 1]: +1 closes, −1 opens, 0 holds); the tool points down at a fixed yaw. Here the
// setpoint is reached by the same IK and servos as OGBench's, with the arm's gravity and
// Coriolis forces compensated before every physics step (gym-hil's operational-space controller
// compensates them too), so the hand holds the commanded pose, a payload included. The arm's
// servo targets follow the IK solution through gym-hil's critically damped response (its
// operational-space gains kp 200, ζ 1: controllers/opspace.py), integrated per physics step in
// joint space (filter_servo_targets), instead of jumping to it at the control step's start: the
// hand then accelerates as gym-hil's does (≈ 5 m/s² for a full 2.5 cm step) and a box held by
// the 2F-85's pads does not slip under full-speed moves.
constexpr double kHilStep = 0.025;  // m per control step at |a| = 1 (gym-hil's EEActionWrapper)
constexpr double kHilLow[3] = {0.2, -0.5, 0.0}, kHilHigh[3] = {0.6, 0.5, 0.5};  // mocap clip (mujoco_gym_env.py)
struct Setpoint {
  double pos[3] = {0, 0, 0};
  double yaw = 0;
  double grip = 0;  // gripper command, 0 open … 1 closed (ctrl / 255)
  double target[6] = {0, 0, 0, 0, 0, 0};     // the IK solution for pos/yaw (servo targets' goal)
  double servo_vel[6] = {0, 0, 0, 0, 0, 0};  // the filtered servo targets' rate (the targets are ctrl)
};
constexpr double kHilKp = 200.0;  // gym-hil opspace.py: pos gain 200, damping ratio 1
constexpr double kHilKd = 28.284271247461902;  // 2·ζ·√kp
IkResult apply_setpoint_action(const mjModel_* m, mjData_* d, const RobotIds& ids, DiffIk& ik, Setpoint& sp,
                               const double a[4]);
// One physics step (dt) of the servo-target filter: ctrl'' = kp·(target − ctrl) − kd·ctrl'
// (semi-implicit Euler), on the arm's actuators.
void filter_servo_targets(mjData_* d, const RobotIds& ids, Setpoint& sp, double dt);
// qfrc_applied = qfrc_bias on the arm's joints (between mj_step1 and mj_step2 of each physics step).
void compensate_arm_bias(const mjModel_* m, mjData_* d, const RobotIds& ids);

// True when a pad touches the body `body` (for the oracles and the grasp tests).
bool finger_touches(const mjModel_* m, const mjData_* d, const RobotIds& ids, int body);

}  // namespace otql::manip
