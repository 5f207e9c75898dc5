// OGBench's humanoid (ogbench/locomaze/assets/humanoid.xml, 1d41409; facts in
// ../shared/locomotion-reference.md §3), as our own MJCF built in code: 13 bodies (torso on a
// free joint, head, lower waist, pelvis, per side thigh, shin, foot, upper arm, lower arm, hand),
// 21 hinges of the 'body' class (damping 0.2, stiffness 1, armature 0.01, limited; big_joint
// damping 5 / stiffness 10; big_stiff_joint stiffness 20), capsule geoms of condim 1, friction
// 0.7, solimp (0.9, 0.99, 0.003), solref (0.015, 1), density 1000; 21 motors (ctrlrange ±1) in
// OGBench's order with its gears; Euler at 0.005 s; the torso's subtree linear velocity sensor.
// Its walking expert (humanoid-xy, SAC for 40M steps) is not built yet.
#pragma once

#include <random>
#include <string>

#include "envs/locomotion/ant.h"
#include "envs/mujoco_model.h"

namespace otql::locomotion {

// The humanoid's MJCF: a floor plane, the humanoid, `extra_worldbody` (e.g. maze walls).
std::string humanoid_mjcf(const Floor& floor = {0, 0, 100, 100}, const std::string& extra_worldbody = "");
const MjModelPtr& humanoid_model();

constexpr int kHumanoidQpos = 28, kHumanoidQvel = 27, kHumanoidAct = 21, kHumanoidObs = 69;

// humanoid.py reset_model (:150-168) after mj_resetData: repeat {root quaternion normalize(U(0, 1)⁴),
// qvel 0.1·N(0, 1), each hinge U(its range); mj_forward (OGBench disables actuation there; here
// ctrl is 0 after the reset, the same for motors, so the shared model stays untouched)} until no contact.
void humanoid_reset(const mjModel* m, mjData* d, std::mt19937_64& rng);
// One control step (humanoid.py:93-104): ctrl ← clip(action); mj_step2; 4 × mj_step; mj_step1.
// False if MuJoCo flagged bad accelerations or the state is not finite.
bool humanoid_physics_step(const mjModel* m, mjData* d, const float* action);
// The 69 values of humanoid.py:106-131 from the current data.
void humanoid_observe(const mjModel* m, const mjData* d, float* obs);

}  // namespace otql::locomotion
