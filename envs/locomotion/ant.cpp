#include "envs/locomotion/ant.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace otql::locomotion {

namespace {
// Leg k (1..4): direction (sx, sy) of its segments and its ankle's axis and range (degrees).
struct Leg {
  int sx, sy;
  const char* ankle_axis;
  int lo, hi;
};
constexpr Leg kLegs[4] = {{1, 1, "-1 1 0", 30, 70}, {-1, 1, "1 1 0", -70, -30}, {-1, -1, "-1 1 0", -70, -30},
                          {1, -1, "1 1 0", 30, 70}};
}  // namespace

std::string ant_mjcf(const Floor& floor, const std::string& extra_worldbody) {
  std::ostringstream x;
  x << "<mujoco model=\"otql-ant\">\n"
       "  <compiler inertiafromgeom=\"true\" angle=\"degree\" coordinate=\"local\"/>\n"
       "  <option timestep=\"0.02\" integrator=\"RK4\"/>\n"
       "  <default>\n"
       "    <joint limited=\"true\" armature=\"1\" damping=\"1\"/>\n"
       "    <geom condim=\"3\" conaffinity=\"0\" margin=\"0.01\" friction=\"1 0.5 0.5\" solref=\"0.02 1\"\n"
       "          solimp=\"0.8 0.8 0.01\" density=\"5\" rgba=\"0.8 0.6 0.4 1\"/>\n"
       "  </default>\n"
       "  <worldbody>\n"
       "    <light directional=\"true\" pos=\"0 0 10\" dir=\"0 0 -1\"/>\n"
       "    <geom name=\"floor\" type=\"plane\" pos=\""
    << floor.x << " " << floor.y << " 0\" size=\"" << floor.half_x << " " << floor.half_y
    << " 40\" conaffinity=\"1\" rgba=\"0.8 0.9 0.8 1\"/>\n"
    << extra_worldbody
    << "    <body name=\"torso\" pos=\"0 0 0.75\">\n"
       "      <camera name=\"track\" mode=\"trackcom\" pos=\"0 -3 0.3\" xyaxes=\"1 0 0 0 0 1\"/>\n"
       "      <geom name=\"torso_geom\" type=\"sphere\" size=\"0.25\" rgba=\"0.3 0.9 0.5 1\"/>\n"
       "      <joint name=\"root\" type=\"free\" limited=\"false\" armature=\"0\" damping=\"0\" margin=\"0.01\"/>\n";
  for (int k = 0; k < 4; ++k) {
    const auto& l = kLegs[k];
    const double ax = 0.2 * l.sx, ay = 0.2 * l.sy;
    x << "      <body name=\"leg_" << k + 1 << "\" pos=\"0 0 0\">\n"
      << "        <geom type=\"capsule\" size=\"0.08\" fromto=\"0 0 0 " << ax << " " << ay << " 0\"/>\n"
      << "        <body name=\"hip_body_" << k + 1 << "\" pos=\"" << ax << " " << ay << " 0\">\n"
      << "          <joint name=\"hip_" << k + 1 << "\" type=\"hinge\" axis=\"0 0 1\" range=\"-30 30\"/>\n"
      << "          <geom type=\"capsule\" size=\"0.08\" fromto=\"0 0 0 " << ax << " " << ay << " 0\"/>\n"
      << "          <body name=\"ankle_body_" << k + 1 << "\" pos=\"" << ax << " " << ay << " 0\">\n"
      << "            <joint name=\"ankle_" << k + 1 << "\" type=\"hinge\" axis=\"" << l.ankle_axis << "\" range=\""
      << l.lo << " " << l.hi << "\"/>\n"
      << "            <geom type=\"capsule\" size=\"0.08\" fromto=\"0 0 0 " << 2 * ax << " " << 2 * ay << " 0\"/>\n"
      << "          </body>\n        </body>\n      </body>\n";
  }
  x << "    </body>\n  </worldbody>\n  <actuator>\n";
  for (int k : {4, 1, 2, 3})  // OGBench's actuator order
    for (const char* j : {"hip_", "ankle_"})
      x << "    <motor joint=\"" << j << k << "\" gear=\"30\" ctrllimited=\"true\" ctrlrange=\"-1 1\"/>\n";
  x << "  </actuator>\n</mujoco>\n";
  return x.str();
}

const MjModelPtr& ant_model() {
  static const MjModelPtr m = load_model_from_xml(ant_mjcf(), "ant");
  return m;
}

void ant_reset(const mjModel* m, mjData* d, std::mt19937_64& rng) {
  mj_resetData(m, d);
  std::uniform_real_distribution<double> u(-0.1, 0.1);
  std::normal_distribution<double> n(0, 1);
  for (int k = 0; k < m->nq; ++k) d->qpos[k] = m->qpos0[k] + u(rng);
  for (int k = 0; k < m->nv; ++k) d->qvel[k] = 0.1 * n(rng);
  mj_forward(m, d);
}

bool ant_physics_step(const mjModel* m, mjData* d, const float* action) {
  for (int k = 0; k < kAntAct; ++k) {
    const double a = double(action[k]);
    d->ctrl[k] = std::isfinite(a) ? std::clamp(a, -1.0, 1.0) : 0.0;
  }
  d->warning[mjWARN_BADQACC].number = 0;
  for (int s = 0; s < 5; ++s) mj_step(m, d);  // frame_skip 5
  if (d->warning[mjWARN_BADQACC].number != 0) return false;
  for (int k = 0; k < m->nq; ++k)
    if (!std::isfinite(d->qpos[k])) return false;
  for (int k = 0; k < m->nv; ++k)
    if (!std::isfinite(d->qvel[k])) return false;
  return true;
}

}  // namespace otql::locomotion
