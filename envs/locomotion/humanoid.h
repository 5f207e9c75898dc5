// OGBench's humanoid (ogbench/locomaze/assets/humanoid.xml, 1d41409; facts in
// ../shared/locomotion-reference.md §3), as our own MJCF built in code: 13 bodies (torso on a
// free joint, head, lower waist, pelvis, per side thigh, shin, foot, upper arm, lower arm, hand),
// 21 hinges of the 'body' class (damping 0.2, stiffness 1, armature 0.01, limited; big_joint
// damping 5 / stiffness 10; big_stiff_joint stiffness 20), capsule geoms of condim 1, friction
// 0.7, solimp (0.9, 0.99, 0.003), solref (0.015, 1), density 1000; 21 motors (ctrlrange ±1) in
// OGBench's order with its gears; Euler at 0.005 s; the torso's subtree linear velocity sensor.
// The humanoidmaze env and its walking expert are not built yet.
#pragma once

#include <string>

#include "envs/mujoco_model.h"

namespace otql::locomotion {

// The humanoid's MJCF: a floor plane, the humanoid, `extra_worldbody` (e.g. maze walls).
std::string humanoid_mjcf(const std::string& extra_worldbody = "");
const MjModelPtr& humanoid_model();

constexpr int kHumanoidQpos = 28, kHumanoidQvel = 27, kHumanoidAct = 21;

}  // namespace otql::locomotion
