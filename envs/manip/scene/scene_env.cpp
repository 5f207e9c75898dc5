#include "envs/manip/scene/scene_env.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace otql::manip {

namespace {
constexpr double kPi = 3.14159265358979323846;
// Drawer body origin when closed: under the middle of its inside (kInDrawer, at table level).
constexpr double kDrawerX = kInDrawer[0], kDrawerY = kInDrawer[1];
// From the drawer origin to the hook point: the middle of the 4.6 cm gap between the front
// panel (outer face +0.09) and the handle bar (inner face +0.136), at the bar's height.
constexpr double kDrawerHookY = 0.113, kDrawerHookZ = 0.075;
// The window panel's body (OGBench window pos) and its hook point: the slot between the two
// fins on the panel's top edge (panel top 0.262, fins up to 0.312); there the fingertips
// (1 cm below the pinch) are 8 mm above the panel and the palm 1.8 cm above the fins.
constexpr double kWindowPos[3] = {0.3, 0.3, 0.202};
constexpr double kWindowHookZ = 0.28;
// Geoms drawn red while their lock is engaged: the button caps, then each slide's handle.
const char* const kLockGeoms[2][4] = {{"button0", "drawer_bar", "drawer_post_l", "drawer_post_r"},
                                      {"button1", "window_fin_l", "window_fin_r", nullptr}};
}  // namespace

void drawer_handle(double q, double p[3]) {
  // The slide axis is −y, so an opening q < 0 moves the drawer toward +y (OGBench's sign).
  p[0] = kDrawerX, p[1] = kDrawerY + kDrawerHookY - q, p[2] = kDrawerHookZ;
}

void window_handle(double q, double p[3]) { p[0] = kWindowPos[0] + q, p[1] = kWindowPos[1], p[2] = kWindowHookZ; }

void in_drawer_position(double q, double p[3]) { p[0] = kInDrawer[0], p[1] = kInDrawer[1] - q, p[2] = kInDrawer[2]; }

bool SceneTask::cube_in_drawer() const { return goal.cube[1] < -0.3; }

// OGBench scene_env.py singletask tasks (../shared/manipulation-reference.md §3). Table cubes
// rest at z 0.02; the in-drawer goal is OGBench's (0.33, −0.356, 0.066), which is this model's
// drawer middle on its floor (top 0.046) when closed.
const std::vector<SceneTask>& scene_tasks() {
  const std::array<double, 3> drawer = {kInDrawer[0], kInDrawer[1], kInDrawer[2]};
  static const std::vector<SceneTask> t = {
      {"task1_open", "open the drawer and the window",
       {{0.35, 0.05, 0.02}, {1, 1}, 0.0, 0.0}, {{0.35, 0.05, 0.02}, {1, 1}, -0.16, 0.2}},
      {"task2_unlock_and_lock", "unlock the drawer and the window, close them, and lock them again",
       {{0.35, -0.05, 0.02}, {0, 0}, -0.16, 0.2}, {{0.35, -0.05, 0.02}, {0, 0}, 0.0, 0.0}},
      {"task3_rearrange_medium", "move the cube toward the window, open the drawer, unlock the window and close it",
       {{0.4, -0.05, 0.02}, {1, 0}, 0.0, 0.2}, {{0.4, 0.15, 0.02}, {1, 1}, -0.16, 0.0}},
      {"task4_put_in_drawer", "unlock the drawer, put the cube in it and close it",
       {{0.35, 0.05, 0.02}, {0, 0}, 0.0, 0.0}, {drawer, {1, 0}, 0.0, 0.0}},
      {"task5_rearrange_hard",
       "put the cube in the closed drawer and open the window, with both locked again at the end",
       {{0.35, 0.15, 0.02}, {0, 0}, 0.0, 0.0}, {drawer, {0, 0}, 0.0, 0.2}},
  };
  return t;
}

std::string scene_mjcf() {
  std::ostringstream o;
  // The cube as the cube family's (OGBench cube_inner.xml: half 0.02, density 1240, solref
  // 0.004 1; contype 3 so that the invisible walls hold it) and its goal marker.
  o << R"(    <body name="cube" pos="0.35 0 0.02">
      <freejoint name="cube"/>
      <geom name="cube" type="box" size="0.02 0.02 0.02" density="1240" solref="0.004 1" contype="3" conaffinity="1" rgba="0.85 0.2 0.2 1"/>
    </body>
    <body name="goal" mocap="true" pos="0.35 0 0.02">
      <geom type="box" size="0.02 0.02 0.02" contype="0" conaffinity="0" rgba="0.85 0.2 0.2 0.25"/>
    </body>
)";
  // Lock buttons: the puzzle's push-button (the cap rests against its upper limit, its spring's
  // reference 5 mm above it: 1 N up, ~6 N for a full press). Pictures colour a locked cap and
  // its slide's handle red (decorate()), as OGBench does.
  for (int k = 0; k < kLockButtons; ++k) {
    const double x = kLockButtonXY[k][0], y = kLockButtonXY[k][1];
    o << "    <geom name=\"housing" << k << "\" type=\"box\" pos=\"" << x << " " << y
      << " 0.012\" size=\"0.04 0.04 0.012\" contype=\"0\" conaffinity=\"0\" rgba=\"0.3 0.3 0.32 1\"/>\n"
      << "    <body name=\"button" << k << "\" pos=\"" << x << " " << y << " " << kLockButtonTop - 0.01 << "\">\n"
      << "      <joint name=\"button" << k << "\" type=\"slide\" axis=\"0 0 1\" limited=\"true\" range=\"-"
      << kLockButtonTravel << " 0\" stiffness=\"200\" springref=\"0.005\" damping=\"1\"/>\n"
      << "      <geom name=\"button" << k
      << "\" type=\"box\" size=\"0.03 0.03 0.01\" mass=\"0.02\" contype=\"1\" conaffinity=\"1\" rgba=\"0.9 0.9 0.9 1\"/>\n"
      << "    </body>\n";
  }
  // Drawer: a fixed case (top at 0.15..0.162, open toward +y at y −0.32, OGBench's case front, so that
  // the 2F-85's links clear it with the fingers at the handle) around a drawer body
  // that slides along −y (q ∈ [−0.16, 0]; frictionloss 2 and damping 2 as OGBench's unlocked
  // drawer). Case and drawer keep 2–12 mm apart, so they never touch. The drawer: floor (top
  // 0.046), walls to 0.1, a front panel to 0.115 and a handle bar 4.6 cm in front of it on two
  // posts; the closed fingers go into that gap and pull the bar or push the panel.
  o << R"(    <geom name="case_top" type="box" pos="0.33 -0.395 0.156" size="0.095 0.075 0.006" rgba="0.45 0.3 0.2 1"/>
    <geom name="case_l" type="box" pos="0.241 -0.395 0.075" size="0.006 0.075 0.075" rgba="0.45 0.3 0.2 1"/>
    <geom name="case_r" type="box" pos="0.419 -0.395 0.075" size="0.006 0.075 0.075" rgba="0.45 0.3 0.2 1"/>
    <geom name="case_back" type="box" pos="0.33 -0.464 0.075" size="0.095 0.006 0.075" rgba="0.45 0.3 0.2 1"/>
    <body name="drawer" pos=")"
    << kDrawerX << " " << kDrawerY << R"( 0">
      <joint name="drawer" type="slide" axis="0 -1 0" limited="true" range="-0.16 0" damping="2" frictionloss="2"/>
      <inertial pos="0 0 0.05" mass="0.5" diaginertia="0.003 0.003 0.003"/>
      <geom name="drawer_floor" type="box" pos="0 0 0.028" size="0.08 0.09 0.018" rgba="0.7 0.55 0.38 1"/>
      <geom name="drawer_l" type="box" pos="-0.075 0 0.073" size="0.005 0.09 0.027" rgba="0.7 0.55 0.38 1"/>
      <geom name="drawer_r" type="box" pos="0.075 0 0.073" size="0.005 0.09 0.027" rgba="0.7 0.55 0.38 1"/>
      <geom name="drawer_back" type="box" pos="0 -0.085 0.073" size="0.07 0.005 0.027" rgba="0.7 0.55 0.38 1"/>
      <geom name="drawer_front" type="box" pos="0 0.085 0.0625" size="0.09 0.005 0.0525" rgba="0.75 0.6 0.42 1"/>
      <geom name="drawer_bar" type="box" pos="0 0.142 0.08" size="0.061 0.006 0.012" rgba="0.85 0.85 0.85 1"/>
      <geom name="drawer_post_l" type="box" pos="-0.055 0.116 0.08" size="0.006 0.026 0.012" rgba="0.85 0.85 0.85 1"/>
      <geom name="drawer_post_r" type="box" pos="0.055 0.116 0.08" size="0.006 0.026 0.012" rgba="0.85 0.85 0.85 1"/>
      <site name="drawer_handle" pos="0 )"
    << kDrawerHookY << " " << kDrawerHookZ << R"(" size="0.004" rgba="1 0 0 0.6" group="3"/>
    </body>
)";
  // Window: a fixed frame (posts at x 0.16 and 0.64 on a solid base up to z 0.13, which keeps
  // the cube from sliding under the window) and a glass panel (x ±0.1, z 0.142..0.262 around
  // OGBench's window position) sliding along +x (q ∈ [0, 0.2]; damping 2, frictionloss 2 as
  // OGBench). Two fins on its top edge, 4 cm apart, make the handle: the closed fingers go into
  // the slot and push either fin.
  o << R"(    <geom name="window_post_l" type="box" pos="0.16 0.3 0.135" size="0.01 0.02 0.135" rgba="0.85 0.85 0.88 1"/>
    <geom name="window_post_r" type="box" pos="0.64 0.3 0.135" size="0.01 0.02 0.135" rgba="0.85 0.85 0.88 1"/>
    <geom name="window_base" type="box" pos="0.4 0.3 0.065" size="0.23 0.02 0.065" rgba="0.85 0.85 0.88 1"/>
    <body name="window" pos=")"
    << kWindowPos[0] << " " << kWindowPos[1] << " " << kWindowPos[2] << R"(">
      <joint name="window" type="slide" axis="1 0 0" limited="true" range="0 0.2" damping="2" frictionloss="2"/>
      <inertial pos="0 0 0" mass="0.3" diaginertia="0.002 0.002 0.002"/>
      <geom name="window_glass" type="box" size="0.1 0.006 0.06" rgba="0.6 0.8 0.95 0.45"/>
      <geom name="window_fin_l" type="box" pos="-0.024 0 0.085" size="0.004 0.015 0.025" rgba="0.85 0.85 0.85 1"/>
      <geom name="window_fin_r" type="box" pos="0.024 0 0.085" size="0.004 0.015 0.025" rgba="0.85 0.85 0.85 1"/>
      <site name="window_handle" pos="0 0 )"
    << kWindowHookZ - kWindowPos[2] << R"(" size="0.004" rgba="1 0 0 0.6" group="3"/>
    </body>
)";
  return scene_mjcf({"", o.str(), "", 0.002});
}

SceneEnv::SceneEnv(std::string name, MjModelPtr model, SceneTask task, ManipOptions opt)
    : ManipEnv(std::move(name), model, opt, 9 + 4 * kLockButtons + 4), task_(std::move(task)) {
  const mjModel* m = this->model();
  const auto joint = [&](const std::string& n) {
    const int j = mj_name2id(m, mjOBJ_JOINT, n.c_str());
    if (j < 0) throw std::runtime_error(this->name() + ": the model lacks joint " + n);
    return j;
  };
  const auto mocap = [&](const std::string& n) {
    const int b = mj_name2id(m, mjOBJ_BODY, n.c_str());
    if (b < 0 || m->body_mocapid[b] < 0) throw std::runtime_error(this->name() + ": the model lacks marker " + n);
    return m->body_mocapid[b];
  };
  cube_qpos_ = m->jnt_qposadr[joint("cube")];
  cube_body_ = mj_name2id(m, mjOBJ_BODY, "cube");
  goal_mocap_ = mocap("goal");
  for (int k = 0; k < kLockButtons; ++k) {
    const int j = joint("button" + std::to_string(k));
    cap_qpos_[size_t(k)] = m->jnt_qposadr[j], cap_dof_[size_t(k)] = m->jnt_dofadr[j];
    for (int g = 0; g < 4; ++g) {
      if (!kLockGeoms[k][g]) continue;
      const int id = mj_name2id(m, mjOBJ_GEOM, kLockGeoms[k][g]);
      if (id < 0) throw std::runtime_error(this->name() + ": the model lacks geom " + kLockGeoms[k][g]);
      lock_geoms_[size_t(k)].push_back(id);
    }
  }
  const char* slides[2] = {"drawer", "window"};
  const double dt = m->opt.timestep;
  for (int k = 0; k < 2; ++k) {
    const int j = joint(slides[k]);
    slide_qpos_[size_t(k)] = m->jnt_qposadr[j], slide_dof_[size_t(k)] = m->jnt_dofadr[j];
    // The slide's generalized inertia: its body's mass (the body hangs off the world) + armature.
    const double mass = m->body_subtreemass[m->jnt_bodyid[j]] + m->dof_armature[slide_dof_[size_t(k)]];
    kp_[size_t(k)] = mass / (dt * dt);
    kd_[size_t(k)] = 0.5 * mass / dt;
  }
}

void SceneEnv::cube_position(double p[3]) const {
  for (int k = 0; k < 3; ++k) p[k] = mj_data()->qpos[cube_qpos_ + k];
}

double SceneEnv::cube_yaw() const { return quat_yaw(mj_data()->qpos + cube_qpos_ + 3); }

double SceneEnv::slide(int k) const { return mj_data()->qpos[slide_qpos_[size_t(k)]]; }

double SceneEnv::slide_velocity(int k) const { return mj_data()->qvel[slide_dof_[size_t(k)]]; }

double SceneEnv::cap_height(int k) const { return mj_data()->qpos[cap_qpos_[size_t(k)]]; }

// Inside the drawer's walls (x ±0.07, y ±0.08 around its middle) and above its floor.
bool SceneEnv::cube_in_drawer() const {
  double p[3], mid[3];
  cube_position(p);
  in_drawer_position(slide(0), mid);
  return std::abs(p[0] - mid[0]) < 0.07 && std::abs(p[1] - mid[1]) < 0.08 && p[2] > 0.05 && p[2] < 0.15;
}

void SceneEnv::set_cube(const double p[3], double yaw) { set_free_pose(cube_qpos_, p, yaw); }

void SceneEnv::set_buttons(const std::array<uint8_t, kLockButtons>& b) {
  for (int k = 0; k < kLockButtons; ++k) {
    if (b[size_t(k)] > 1) throw std::invalid_argument(name() + ": button states must be 0 or 1");
    if (b[size_t(k)] == 0 && buttons_[size_t(k)] != 0) anchor_[size_t(k)] = slide(k);
  }
  buttons_ = b;
}

void SceneEnv::set_slide(int k, double q) {
  q = std::clamp(q, kSlideLow[k], kSlideHigh[k]);
  data()->qpos[slide_qpos_[size_t(k)]] = q;
  data()->qvel[slide_dof_[size_t(k)]] = 0;
  anchor_[size_t(k)] = q;
}

void SceneEnv::show_goal() {
  for (int k = 0; k < 3; ++k) data()->mocap_pos[3 * goal_mocap_ + k] = task_.goal.cube[size_t(k)];
}

void SceneEnv::decorate(mjvScene& scn) const {
  const float red[4] = {0.9f, 0.15f, 0.15f, 1.f}, white[4] = {0.92f, 0.92f, 0.92f, 1.f};
  for (int i = 0; i < scn.ngeom; ++i) {
    mjvGeom& g = scn.geoms[i];
    if (g.objtype != mjOBJ_GEOM) continue;
    for (int k = 0; k < kLockButtons; ++k)
      for (int id : lock_geoms_[size_t(k)])
        if (g.objid == id) std::copy(locked(k) ? red : white, (locked(k) ? red : white) + 4, g.rgba);
  }
}

void SceneEnv::place_objects(std::mt19937_64& rng) {
  // OGBench's task reset: the start's cube xy + U(±0.01), yaw U(0, 2π); drawer and window
  // openings + U(±0.01), clipped to their ranges.
  std::uniform_real_distribution<double> jitter(-0.01, 0.01), yaw(0.0, 2 * kPi);
  const auto& s = task_.start;
  double p[3] = {s.cube[0] + jitter(rng), s.cube[1] + jitter(rng), s.cube[2]};
  set_cube(p, yaw(rng));
  const double drawer = s.drawer + jitter(rng), window = s.window + jitter(rng);
  set_slide(0, drawer);
  set_slide(1, window);
  buttons_ = s.buttons;
  presses_ = 0;
  show_goal();
}

void SceneEnv::write_objects(float* out) const {
  write_body_pose(mj_data(), cube_qpos_, out);
  for (int k = 0; k < kLockButtons; ++k) {
    float* b = out + 9 + 4 * k;
    b[0] = float(buttons_[size_t(k)] == 0);
    b[1] = float(buttons_[size_t(k)] == 1);
    b[2] = float(cap_height(k) * 120.0);
    b[3] = float(mj_data()->qvel[cap_dof_[size_t(k)]]);
  }
  // OGBench's scales: drawer q·18, window q·15; velocities raw.
  out[17] = float(slide(0) * 18.0);
  out[18] = float(slide_velocity(0));
  out[19] = float(slide(1) * 15.0);
  out[20] = float(slide_velocity(1));
}

int SceneEnv::solved_from_obs(const float* obs) const {
  const float* o = obs + kRobotObs;
  const auto& g = task_.goal;
  double p[3];
  read_obs_position(o, p);
  int solved = std::hypot(p[0] - g.cube[0], p[1] - g.cube[1], p[2] - g.cube[2]) <= kSceneCubeTolerance;
  for (int k = 0; k < kLockButtons; ++k) solved += (o[9 + 4 * k + 1] > 0.5f) == (g.buttons[size_t(k)] == 1);
  solved += std::abs(double(o[17]) / 18.0 - g.drawer) <= kSlideTolerance;
  solved += std::abs(double(o[19]) / 15.0 - g.window) <= kSlideTolerance;
  return solved;
}

// As CubeEnv: the walls keep the cube on the table; a cube below it or far off means the
// simulation went wrong (or the cube was thrown), and the episode ends, flagged. (OGBench
// instead re-places the cube at random when it leaves the workspace by more than 0.2.)
bool SceneEnv::objects_in_bounds() const {
  double p[3];
  cube_position(p);
  return !(p[2] < -0.01 || p[2] > 0.6 || p[0] < 0.15 || p[0] > 0.7 || std::abs(p[1]) > 0.45);
}

void SceneEnv::before_control_step() {
  for (int k = 0; k < kLockButtons; ++k) pre_[size_t(k)] = cap_height(k);
}

// A press counts once per control step: the cap was above the press height before the step
// and at or below it after (OGBench's rule). It toggles its own lock only; a lock engages where
// its slide is at that moment.
void SceneEnv::after_control_step() {
  for (int k = 0; k < kLockButtons; ++k)
    if (pre_[size_t(k)] > kLockButtonPress && cap_height(k) <= kLockButtonPress) {
      buttons_[size_t(k)] ^= 1;
      if (locked(k)) anchor_[size_t(k)] = slide(k);
      else data()->qfrc_applied[slide_dof_[size_t(k)]] = 0;
      ++presses_;
    }
}

// The lock (see the header): a spring-damper to the anchor on a locked slide, nothing on a free
// one. Recomputed from the state before every physics step, so it is part of the dynamics, not
// a correction after them.
void SceneEnv::before_substep() {
  mjData* d = data();
  for (int k = 0; k < 2; ++k) {
    const int dof = slide_dof_[size_t(k)];
    d->qfrc_applied[dof] =
        locked(k) ? -kp_[size_t(k)] * (slide(k) - anchor_[size_t(k)]) - kd_[size_t(k)] * d->qvel[dof] : 0.0;
  }
}

std::vector<double> SceneEnv::extra_state() const {
  return {double(buttons_[0]), double(buttons_[1]), anchor_[0], anchor_[1], double(presses_)};
}

void SceneEnv::set_extra_state(const double* s, size_t n) {
  if (n != 5) throw std::invalid_argument(name() + ": bad scene state");
  for (int k = 0; k < kLockButtons; ++k) {
    if (s[k] != 0 && s[k] != 1) throw std::invalid_argument(name() + ": button states must be 0 or 1");
    buttons_[size_t(k)] = uint8_t(s[k]);
  }
  anchor_[0] = s[2], anchor_[1] = s[3];
  presses_ = int(s[4]);
  show_goal();  // mocap positions are not in the saved state
}

}  // namespace otql::manip
