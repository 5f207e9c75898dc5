// The manipulation suite's robot and table as MJCF text: OGBench's UR5e arm with a Robotiq 2F-85
// gripper (OGBench ogbench/manipspace/descriptions/universal_robots_ur5e/ur5e.xml and
// robotiq_2f85/2f85.xml, attached as manipspace_env.py:179-192 does), written from those files'
// facts with primitive geometry (no meshes): every body, joint, inertial, actuator, equality and
// contact setting the dynamics depend on, with its source line in mjcf.cpp. The deviations
// (integrator, collision stand-ins for meshes) are listed in docs/manipulation.md.
//
// Units: m, rad, kg, s; world frame z up, table top (a floor plane) at z = 0; the arm's base at
// the origin, yawed +90°.
#pragma once

#include <string>

namespace otql::manip {

// The scene around a family's objects: <option>, <visual>, defaults, the table, the walls,
// lights, the cameras and the robot, around `assets`, `objects` (worldbody children) and `extra`
// (equality/contact/... sections). `physics_dt` is the MuJoCo timestep.
struct SceneXml {
  std::string assets, objects, extra;
  double physics_dt = 0.002;  // OGBench physics_timestep (manipspace_env.py:27)
  int noslip_iterations = 0;  // gym-hil's tasks: 5 (mujoco_gym_env.py)
};
std::string scene_mjcf(const SceneXml& parts);

// The arm alone (no gripper, no scene): the model OGBench's IK controller solves on
// (manipspace_env.py:107-113 compiles ur5e.xml by itself). Same bodies and joints as the scene's.
std::string arm_mjcf();

}  // namespace otql::manip
