#include "envs/manip/robot/ik.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <mutex>
#include <stdexcept>

#include "envs/manip/robot/mjcf.h"

namespace otql::manip {

namespace {

MjModelPtr arm_model() {
  static std::once_flag once;
  static MjModelPtr model;
  std::call_once(once, [] { model = load_model_from_xml(arm_mjcf(), "ur5e-ik"); });
  return model;
}

// Solves the 6×6 system A x = b in place by Gaussian elimination with partial pivoting.
void solve6(double A[6][6], double b[6], double x[6]) {
  for (int c = 0; c < 6; ++c) {
    int p = c;
    for (int r = c + 1; r < 6; ++r)
      if (std::abs(A[r][c]) > std::abs(A[p][c])) p = r;
    if (p != c) {
      std::swap_ranges(A[c], A[c] + 6, A[p]);
      std::swap(b[c], b[p]);
    }
    const double piv = A[c][c];
    for (int r = c + 1; r < 6; ++r) {
      const double f = piv != 0 ? A[r][c] / piv : 0.0;
      for (int k = c; k < 6; ++k) A[r][k] -= f * A[c][k];
      b[r] -= f * b[c];
    }
  }
  for (int r = 5; r >= 0; --r) {
    double s = b[r];
    for (int k = r + 1; k < 6; ++k) s -= A[r][k] * x[k];
    x[r] = A[r][r] != 0 ? s / A[r][r] : 0.0;
  }
}

}  // namespace

DiffIk::DiffIk() : model_(arm_model()), data_(make_data(model_.get())) {
  site_ = mj_name2id(model_.get(), mjOBJ_SITE, "attachment_site");
  if (site_ < 0 || model_->nv != 6 || model_->nq != 6) throw std::logic_error("ur5e-ik: unexpected arm model");
}

void DiffIk::errors(const double pos[3], const double quat[4], double e[6]) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  for (int k = 0; k < 3; ++k) e[k] = pos[k] - d->site_xpos[3 * site_ + k];
  // diff_ik.py:52-58: e_rot = quat2vel(target · conj(current)).
  double cur[4], inv[4], err[4];
  mju_mat2Quat(cur, d->site_xmat + 9 * site_);
  mju_negQuat(inv, cur);
  mju_mulQuat(err, quat, inv);
  mju_quat2Vel(e + 3, err, 1.0);
  (void)m;
}

IkResult DiffIk::solve(const double pos[3], const double quat[4], const double q0[6], double q[6]) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  std::copy(q0, q0 + 6, d->qpos);
  IkResult r;
  double e[6], jac[18 + 18];
  for (int it = 0;; ++it) {
    mj_kinematics(m, d);
    mj_comPos(m, d);  // needed by mj_jacSite
    errors(pos, quat, e);
    r.pos_error = std::sqrt(e[0] * e[0] + e[1] * e[1] + e[2] * e[2]);
    r.rot_error = std::sqrt(e[3] * e[3] + e[4] * e[4] + e[5] * e[5]);
    r.iterations = it;
    if (r.pos_error <= kPosTol && r.rot_error <= kRotTol) {
      r.converged = true;
      break;
    }
    if (it == kMaxIterations) break;
    mj_jacSite(m, d, jac, jac + 18, site_);  // rows: 3 translational, then 3 rotational, 6 columns each
    double H[6][6], y[6], dq[6];
    for (int i = 0; i < 6; ++i)
      for (int j = 0; j < 6; ++j) {
        double s = 0;
        for (int k = 0; k < 6; ++k) s += jac[6 * i + k] * jac[6 * j + k];
        H[i][j] = s + (i == j ? kDamping : 0.0);
      }
    solve6(H, e, y);
    double big = 0;
    for (int k = 0; k < 6; ++k) {
      double s = 0;
      for (int i = 0; i < 6; ++i) s += jac[6 * i + k] * y[i];
      dq[k] = s;
      big = std::max(big, std::abs(s));
    }
    const double scale = big > kMaxStep ? kMaxStep / big : 1.0;
    for (int k = 0; k < 6; ++k) d->qpos[k] += scale * dq[k];  // hinges: mj_integratePos adds
  }
  std::copy(d->qpos, d->qpos + 6, q);
  return r;
}

void DiffIk::attachment_pose(const double q[6], double pos[3], double quat[4]) {
  mjData* d = data_.get();
  std::copy(q, q + 6, d->qpos);
  mj_kinematics(model_.get(), d);
  for (int k = 0; k < 3; ++k) pos[k] = d->site_xpos[3 * site_ + k];
  mju_mat2Quat(quat, d->site_xmat + 9 * site_);
}

}  // namespace otql::manip
