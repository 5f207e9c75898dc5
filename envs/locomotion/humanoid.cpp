#include "envs/locomotion/humanoid.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace otql::locomotion {

namespace {

struct Hinge {
  const char* name;
  const char* pos;  // "" = the body origin
  const char* axis;
  int lo, hi;
  const char* cls;        // "" = body, big_joint, big_stiff_joint
  const char* stiffness;  // "" = the class's
};

void hinge(std::ostringstream& x, const Hinge& h, const std::string& indent) {
  x << indent << "<joint name=\"" << h.name << "\" axis=\"" << h.axis << "\" range=\"" << h.lo << " " << h.hi << "\"";
  if (*h.pos) x << " pos=\"" << h.pos << "\"";
  if (*h.cls) x << " class=\"" << h.cls << "\"";
  if (*h.stiffness) x << " stiffness=\"" << h.stiffness << "\"";
  x << "/>\n";
}

void capsule(std::ostringstream& x, const char* name, const char* fromto, const char* r, const std::string& indent) {
  x << indent << "<geom name=\"" << name << "\" fromto=\"" << fromto << "\" size=\"" << r << "\"/>\n";
}

// One leg; s = "right" or "left" (y mirrored, and the left hip's x and z axes reversed).
void leg(std::ostringstream& x, bool right) {
  const std::string s = right ? "right" : "left", in = "          ";
  x << in << "<body name=\"" << s << "_thigh\" pos=\"0 " << (right ? "-.1" : ".1") << " -.04\">\n";
  hinge(x, {(s + "_hip_x").c_str(), "", right ? "1 0 0" : "-1 0 0", -25, 5, "big_joint", ""}, in + "  ");
  hinge(x, {(s + "_hip_z").c_str(), "", right ? "0 0 1" : "0 0 -1", -60, 35, "big_joint", ""}, in + "  ");
  hinge(x, {(s + "_hip_y").c_str(), "", "0 1 0", right ? -110 : -120, 20, "big_stiff_joint", ""}, in + "  ");
  capsule(x, (s + "_thigh").c_str(), right ? "0 0 0 0 .01 -.34" : "0 0 0 0 -.01 -.34", ".06", in + "  ");
  x << in << "  <body name=\"" << s << "_shin\" pos=\"0 " << (right ? ".01" : "-.01") << " -.403\">\n";
  hinge(x, {(s + "_knee").c_str(), "0 0 .02", "0 -1 0", -160, 2, "", ""}, in + "    ");
  capsule(x, (s + "_shin").c_str(), "0 0 0 0 0 -.3", ".049", in + "    ");
  x << in << "    <body name=\"" << s << "_foot\" pos=\"0 0 -.39\">\n";
  hinge(x, {(s + "_ankle_y").c_str(), "0 0 .08", "0 1 0", -50, 50, "", "6"}, in + "      ");
  hinge(x, {(s + "_ankle_x").c_str(), "0 0 .04", "1 0 .5", -50, 50, "", "3"}, in + "      ");
  capsule(x, (s + "_foot_a").c_str(), right ? "-.07 -.02 0 .14 -.04 0" : "-.07 .02 0 .14 .04 0", ".027", in + "      ");
  capsule(x, (s + "_foot_b").c_str(), right ? "-.07 0 0 .14 .02 0" : "-.07 0 0 .14 -.02 0", ".027", in + "      ");
  x << in << "    </body>\n" << in << "  </body>\n" << in << "</body>\n";
}

void arm(std::ostringstream& x, bool right) {
  const std::string s = right ? "right" : "left", in = "      ";
  x << in << "<body name=\"" << s << "_upper_arm\" pos=\"0 " << (right ? "-.17" : ".17") << " .06\">\n";
  hinge(x, {(s + "_shoulder1").c_str(), "", right ? "2 1 1" : "2 -1 1", right ? -85 : -60, right ? 60 : 85, "", ""}, in + "  ");
  hinge(x, {(s + "_shoulder2").c_str(), "", right ? "0 -1 1" : "0 1 1", right ? -85 : -60, right ? 60 : 85, "", ""}, in + "  ");
  capsule(x, (s + "_upper_arm").c_str(), right ? "0 0 0 .16 -.16 -.16" : "0 0 0 .16 .16 -.16", ".04", in + "  ");
  x << in << "  <body name=\"" << s << "_lower_arm\" pos=\".18 " << (right ? "-.18" : ".18") << " -.18\">\n";
  hinge(x, {(s + "_elbow").c_str(), "", right ? "0 -1 1" : "0 -1 -1", -90, 50, "", "0"}, in + "    ");
  capsule(x, (s + "_lower_arm").c_str(), right ? ".01 .01 .01 .17 .17 .17" : ".01 -.01 .01 .17 -.17 .17", ".031", in + "    ");
  x << in << "    <body name=\"" << s << "_hand\" pos=\".18 " << (right ? ".18" : "-.18") << " .18\">\n"
    << in << "      <geom name=\"" << s << "_hand\" type=\"sphere\" size=\".04\"/>\n"
    << in << "    </body>\n" << in << "  </body>\n" << in << "</body>\n";
}

}  // namespace

std::string humanoid_mjcf(const Floor& floor, const std::string& extra_worldbody) {
  std::ostringstream x;
  x << "<mujoco model=\"otql-humanoid\">\n"
       "  <option timestep=\"0.005\"/>\n"
       "  <default>\n"
       "    <motor ctrlrange=\"-1 1\" ctrllimited=\"true\"/>\n"
       "    <default class=\"body\">\n"
       "      <geom type=\"capsule\" condim=\"1\" friction=\"0.7\" solimp=\"0.9 0.99 0.003\" solref=\"0.015 1\" rgba=\"0.7 0.5 0.3 1\"/>\n"
       "      <joint type=\"hinge\" damping=\"0.2\" stiffness=\"1\" armature=\"0.01\" limited=\"true\" solimplimit=\"0 0.99 0.01\"/>\n"
       "      <default class=\"big_joint\">\n"
       "        <joint damping=\"5\" stiffness=\"10\"/>\n"
       "        <default class=\"big_stiff_joint\"><joint stiffness=\"20\"/></default>\n"
       "      </default>\n"
       "    </default>\n"
       "  </default>\n"
       "  <worldbody>\n"
       "    <light directional=\"true\" pos=\"0 0 10\" dir=\"0 0 -1\"/>\n"
       "    <geom name=\"floor\" type=\"plane\" conaffinity=\"1\" pos=\""
    << floor.x << " " << floor.y << " 0\" size=\"" << floor.half_x << " " << floor.half_y
    << " .2\" rgba=\"0.2 0.25 0.3 1\"/>\n"
    << extra_worldbody
    << "    <body name=\"torso\" pos=\"0 0 1.5\" childclass=\"body\">\n"
       "      <freejoint name=\"root\"/>\n"
       "      <geom name=\"torso\" fromto=\"0 -.07 0 0 .07 0\" size=\".07\"/>\n"
       "      <geom name=\"upper_waist\" fromto=\"-.01 -.06 -.12 -.01 .06 -.12\" size=\".06\"/>\n"
       "      <body name=\"head\" pos=\"0 0 .19\">\n"
       "        <geom name=\"head\" type=\"sphere\" size=\".09\"/>\n"
       "      </body>\n"
       "      <body name=\"lower_waist\" pos=\"-.01 0 -.26\" quat=\"1 0 -.002 0\">\n"
       "        <geom name=\"lower_waist\" fromto=\"0 -.06 0 0 .06 0\" size=\".06\"/>\n";
  hinge(x, {"abdomen_z", "0 0 .065", "0 0 1", -45, 45, "big_stiff_joint", ""}, "        ");
  hinge(x, {"abdomen_y", "0 0 .065", "0 1 0", -75, 30, "big_joint", ""}, "        ");
  x << "        <body name=\"pelvis\" pos=\"0 0 -.165\" quat=\"1 0 -.002 0\">\n";
  hinge(x, {"abdomen_x", "0 0 .1", "1 0 0", -35, 35, "big_joint", ""}, "          ");
  x << "          <geom name=\"butt\" fromto=\"-.02 -.07 0 -.02 .07 0\" size=\".09\"/>\n";
  leg(x, true);
  leg(x, false);
  x << "        </body>\n      </body>\n";
  arm(x, true);
  arm(x, false);
  x << "    </body>\n  </worldbody>\n  <actuator>\n";
  const std::pair<const char*, int> motors[21] = {
      {"abdomen_y", 40},        {"abdomen_z", 40},        {"abdomen_x", 40},     {"right_hip_x", 40},
      {"right_hip_z", 40},      {"right_hip_y", 120},     {"right_knee", 80},    {"right_ankle_x", 20},
      {"right_ankle_y", 20},    {"left_hip_x", 40},       {"left_hip_z", 40},    {"left_hip_y", 120},
      {"left_knee", 80},        {"left_ankle_x", 20},     {"left_ankle_y", 20},  {"right_shoulder1", 20},
      {"right_shoulder2", 20},  {"right_elbow", 40},      {"left_shoulder1", 20}, {"left_shoulder2", 20},
      {"left_elbow", 40}};
  for (const auto& [j, g] : motors) x << "    <motor name=\"" << j << "\" joint=\"" << j << "\" gear=\"" << g << "\"/>\n";
  x << "  </actuator>\n  <sensor>\n    <subtreelinvel name=\"torso_subtreelinvel\" body=\"torso\"/>\n  </sensor>\n</mujoco>\n";
  return x.str();
}

void humanoid_reset(const mjModel* m, mjData* d, std::mt19937_64& rng) {
  std::uniform_real_distribution<double> u01(0, 1);
  std::normal_distribution<double> n(0, 1);
  mj_resetData(m, d);  // ctrl = 0: the motors exert nothing, which is what OGBench's disabled
                       // actuation gives; the shared mjModel is never modified (other threads step it)
  for (int attempt = 0; attempt < 10000; ++attempt) {
    double q[4], len = 0;
    for (double& v : q) v = u01(rng), len += v * v;
    len = std::sqrt(len);
    for (int k = 0; k < 4; ++k) d->qpos[3 + k] = len > 0 ? q[k] / len : (k == 0 ? 1 : 0);
    for (int k = 0; k < m->nv; ++k) d->qvel[k] = 0.1 * n(rng);
    for (int j = 1; j < m->njnt; ++j) {  // every hinge uniformly in its range
      const double lo = m->jnt_range[2 * j], hi = m->jnt_range[2 * j + 1];
      d->qpos[m->jnt_qposadr[j]] = lo + (hi - lo) * u01(rng);
    }
    mj_forward(m, d);
    if (d->ncon == 0) return;
  }
  throw std::runtime_error("humanoid reset: no contact-free start in 10 000 draws");
}

bool humanoid_physics_step(const mjModel* m, mjData* d, const float* action) {
  for (int k = 0; k < m->nu; ++k) {
    const double a = double(action[k]);
    d->ctrl[k] = std::isfinite(a) ? std::clamp(a, -1.0, 1.0) : 0.0;
  }
  d->warning[mjWARN_BADQACC].number = 0;
  mj_step2(m, d);
  for (int s = 0; s < 4; ++s) mj_step(m, d);
  mj_step1(m, d);
  if (d->warning[mjWARN_BADQACC].number != 0) return false;
  for (int k = 0; k < m->nq; ++k)
    if (!std::isfinite(d->qpos[k])) return false;
  return true;
}

void humanoid_observe(const mjModel* m, const mjData* d, float* obs) {
  (void)m;
  int o = 0;
  obs[o++] = float(d->qpos[0]), obs[o++] = float(d->qpos[1]);       // root xy
  for (int k = 7; k < kHumanoidQpos; ++k) obs[o++] = float(d->qpos[k]);  // the 21 hinges
  constexpr int kTorso = 1, kHead = 2, kRightFoot = 7, kLeftFoot = 10, kRightHand = 13, kLeftHand = 16;
  obs[o++] = float(d->xpos[3 * kHead + 2]);                           // head height
  const double* R = d->xmat + 9 * kTorso;                              // torso → world, row-major
  const double* p = d->xpos + 3 * kTorso;
  for (int b : {kLeftHand, kLeftFoot, kRightHand, kRightFoot}) {      // extremities in the torso's frame
    const double v[3] = {d->xpos[3 * b] - p[0], d->xpos[3 * b + 1] - p[1], d->xpos[3 * b + 2] - p[2]};
    for (int i = 0; i < 3; ++i) obs[o++] = float(R[i] * v[0] + R[3 + i] * v[1] + R[6 + i] * v[2]);
  }
  for (int k = 6; k < 9; ++k) obs[o++] = float(R[k]);                 // torso xmat[6:9]
  for (int k = 0; k < 3; ++k) obs[o++] = float(d->sensordata[k]);     // torso subtree COM velocity
  for (int k = 0; k < kHumanoidQvel; ++k) obs[o++] = float(d->qvel[k]);
}

const MjModelPtr& humanoid_model() {
  static const MjModelPtr m = load_model_from_xml(humanoid_mjcf(), "humanoid");
  return m;
}

}  // namespace otql::locomotion
