#include "envs/manip/plan/lie.h"

#include <cmath>

namespace otql::manip::plan {

namespace {
// Below this squared angle the maps use their Taylor expansions (lie/utils.py:5-9, float64).
constexpr double kEps = 1e-10;

using Mat3 = std::array<std::array<double, 3>, 3>;

Mat3 skew(const std::array<double, 3>& w) {
  return {{{0, -w[2], w[1]}, {w[2], 0, -w[0]}, {-w[1], w[0], 0}}};
}

Mat3 mul(const Mat3& a, const Mat3& b) {
  Mat3 c{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      for (int k = 0; k < 3; ++k) c[i][j] += a[i][k] * b[k][j];
  return c;
}

std::array<double, 3> mat_vec(const Mat3& m, const std::array<double, 3>& v) {
  std::array<double, 3> r{};
  for (int i = 0; i < 3; ++i) r[i] = m[i][0] * v[0] + m[i][1] * v[1] + m[i][2] * v[2];
  return r;
}

// I + a·S + b·S² for S = skew(ω).
Mat3 series(const std::array<double, 3>& w, double a, double b) {
  const Mat3 s = skew(w), s2 = mul(s, s);
  Mat3 m{};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) m[i][j] = (i == j ? 1.0 : 0.0) + a * s[i][j] + b * s2[i][j];
  return m;
}
}  // namespace

Quat operator*(const Quat& a, const Quat& b) {
  return {a.w * b.w - a.x * b.x - a.y * b.y - a.z * b.z, a.w * b.x + a.x * b.w + a.y * b.z - a.z * b.y,
          a.w * b.y - a.x * b.z + a.y * b.w + a.z * b.x, a.w * b.z + a.x * b.y - a.y * b.x + a.z * b.w};
}

Quat conjugate(const Quat& q) { return {q.w, -q.x, -q.y, -q.z}; }

Quat quat_exp(const std::array<double, 3>& w) {
  const double t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  double re, im;
  if (t2 < kEps) {
    re = 1.0 - t2 / 8.0 + t2 * t2 / 384.0;
    im = 0.5 - t2 / 48.0 + t2 * t2 / 3840.0;
  } else {
    const double t = std::sqrt(t2);
    re = std::cos(0.5 * t);
    im = std::sin(0.5 * t) / t;
  }
  return {re, im * w[0], im * w[1], im * w[2]};
}

std::array<double, 3> quat_log(const Quat& q) {
  const double n2 = q.x * q.x + q.y * q.y + q.z * q.z;
  double f;
  if (n2 < kEps) {
    f = 2.0 / q.w - 2.0 / 3.0 * n2 / (q.w * q.w * q.w);
  } else {
    const double n = std::sqrt(n2);
    // −q is the same rotation: take the hemisphere with w ≥ 0, so the angle is at most π.
    f = 2.0 * std::atan2(q.w < 0 ? -n : n, std::abs(q.w)) / n;
  }
  return {f * q.x, f * q.y, f * q.z};
}

std::array<double, 3> rotate(const Quat& q, const std::array<double, 3>& v) {
  const Quat r = q * Quat{0, v[0], v[1], v[2]} * conjugate(q);
  return {r.x, r.y, r.z};
}

Quat from_yaw(double yaw) { return quat_exp({0, 0, yaw}); }

double yaw_of(const Quat& q) {
  return std::atan2(2 * (q.w * q.z + q.x * q.y), 1 - 2 * (q.y * q.y + q.z * q.z));
}

Quat interpolate(const Quat& a, const Quat& b, double alpha) {
  auto w = quat_log(conjugate(a) * b);
  for (auto& c : w) c *= alpha;
  return a * quat_exp(w);
}

Pose operator*(const Pose& a, const Pose& b) {
  const auto t = rotate(a.rot, b.pos);
  return {a.rot * b.rot, {t[0] + a.pos[0], t[1] + a.pos[1], t[2] + a.pos[2]}};
}

Pose inverse(const Pose& p) {
  const Quat r = conjugate(p.rot);
  const auto t = rotate(r, p.pos);
  return {r, {-t[0], -t[1], -t[2]}};
}

Pose pose_exp(const std::array<double, 6>& tg) {
  const std::array<double, 3> v{tg[0], tg[1], tg[2]}, w{tg[3], tg[4], tg[5]};
  const double t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  Pose p;
  p.rot = quat_exp(w);
  if (t2 < kEps) {
    p.pos = rotate(p.rot, v);  // se3.py:81-82: V ≈ R for tiny angles
  } else {
    const double t = std::sqrt(t2);
    p.pos = mat_vec(series(w, (1.0 - std::cos(t)) / t2, (t - std::sin(t)) / (t2 * t)), v);
  }
  return p;
}

std::array<double, 6> pose_log(const Pose& p) {
  const auto w = quat_log(p.rot);
  const double t2 = w[0] * w[0] + w[1] * w[1] + w[2] * w[2];
  Mat3 vinv;
  if (t2 < kEps) {
    vinv = series(w, -0.5, 1.0 / 12.0);
  } else {
    const double t = std::sqrt(t2);
    vinv = series(w, -0.5, (1.0 - t * std::cos(0.5 * t) / (2.0 * std::sin(0.5 * t))) / t2);
  }
  const auto v = mat_vec(vinv, p.pos);
  return {v[0], v[1], v[2], w[0], w[1], w[2]};
}

Pose interpolate(const Pose& a, const Pose& b, double alpha) {
  auto d = pose_log(inverse(a) * b);
  for (auto& c : d) c *= alpha;
  return a * pose_exp(d);
}

Pose pose_from(const std::array<double, 3>& pos, double yaw) { return {from_yaw(yaw), pos}; }

}  // namespace otql::manip::plan
