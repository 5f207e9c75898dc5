// Rigid-body poses for the plan oracle (OGBench ogbench/manipspace/lie/{so3,se3,utils}.py
// conventions, our own code): unit quaternions (w, x, y, z), poses = rotation + translation,
// the exponential and logarithm maps, and geodesic interpolation p0 · exp(α · log(p0⁻¹ · p1))
// (lie/utils.py:32-36). The plans only use rotations about z, but the maps are the general ones,
// so the SE(3) midpoint of two poses is the screw-motion midpoint OGBench computes (its xy is not
// the mean of the two xy when the yaws differ).
#pragma once

#include <array>

namespace otql::manip::plan {

struct Quat {
  double w = 1, x = 0, y = 0, z = 0;
};

Quat operator*(const Quat& a, const Quat& b);  // Hamilton product (so3.py:169-182)
Quat conjugate(const Quat& q);                  // the inverse of a unit quaternion
Quat quat_exp(const std::array<double, 3>& omega);  // rotation vector -> quaternion (so3.py:121-136)
// Quaternion -> rotation vector, angle in [−π, π] (q and −q give the same vector; so3.py:138-153).
std::array<double, 3> quat_log(const Quat& q);
std::array<double, 3> rotate(const Quat& q, const std::array<double, 3>& v);
Quat from_yaw(double yaw);   // rotation about z (SO3.from_z_radians, so3.py:55-57)
double yaw_of(const Quat& q);  // atan2 yaw in (−π, π] (so3.py:110-112)
// Slerp along the shorter arc, α ∈ [0, 1].
Quat interpolate(const Quat& a, const Quat& b, double alpha);

struct Pose {
  Quat rot;
  std::array<double, 3> pos{0, 0, 0};
};

Pose operator*(const Pose& a, const Pose& b);  // a then b in a's frame (se3.py:140-144)
Pose inverse(const Pose& p);                   // se3.py:123-128
Pose pose_exp(const std::array<double, 6>& tangent);  // (v, ω) -> pose (se3.py:72-92)
std::array<double, 6> pose_log(const Pose& p);         // pose -> (v, ω) (se3.py:94-112)
Pose interpolate(const Pose& a, const Pose& b, double alpha);
Pose pose_from(const std::array<double, 3>& pos, double yaw);  // to_pose (plan_oracle.py:44-48)

}  // namespace otql::manip::plan
