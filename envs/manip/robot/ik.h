// OGBench's differential inverse kinematics (ogbench/manipspace/controllers/diff_ik.py): damped
// least squares on the arm-only model for the attachment site's pose, started from the arm's
// current joints. Each iteration: forward kinematics; stop when ‖position error‖ ≤ 1e-4 m and
// ‖rotation error‖ ≤ 1e-4 rad; else Δq = Jᵀ(JJᵀ + 1e-12·I)⁻¹e, scaled down so that max |Δq| ≤ 45°,
// q += Δq; at most 20 iterations (diff_ik.py:16-20,93-120). No nullspace term (OGBench passes no
// qpos0), no joint limits.
#pragma once

#include "envs/mujoco_model.h"

namespace otql::manip {

struct IkResult {
  int iterations = 0;
  double pos_error = 0, rot_error = 0;  // at the returned q (m, rad)
  bool converged = false;
};

class DiffIk {
 public:
  static constexpr int kMaxIterations = 20;       // diff_ik.py:97
  static constexpr double kPosTol = 1e-4;         // diff_ik.py:98
  static constexpr double kRotTol = 1e-4;         // diff_ik.py:99
  static constexpr double kDamping = 1e-12;       // diff_ik.py:18
  static constexpr double kMaxStep = 0.7853981633974483;  // 45°, diff_ik.py:19

  DiffIk();  // the arm model is compiled once and shared; the mjData is this solver's own
  // Joint positions q (6) that put the attachment site at `pos` with orientation `quat` (wxyz),
  // iterating from `q0`.
  IkResult solve(const double pos[3], const double quat[4], const double q0[6], double q[6]);
  // The attachment site's pose at joints q (forward kinematics on the arm model).
  void attachment_pose(const double q[6], double pos[3], double quat[4]);

 private:
  MjModelPtr model_;
  MjDataPtr data_;
  int site_ = -1;
  void errors(const double pos[3], const double quat[4], double e[6]);
};

}  // namespace otql::manip
