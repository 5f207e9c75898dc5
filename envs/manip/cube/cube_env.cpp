#include "envs/manip/cube/cube_env.h"

#include <mujoco/mujoco.h>

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace otql::manip {

namespace {
constexpr double kPi = 3.14159265358979323846;
// Red, blue, orange (cube_env.py:45-49 with manipspace_env.py's colour table).
const char* kCubeRgba[3] = {"0.96 0.26 0.33 1", "0.35 0.55 0.91 1", "1 0.69 0.21 1"};
const char* kGoalRgba[3] = {"0.96 0.26 0.33 0.25", "0.35 0.55 0.91 0.25", "1 0.69 0.21 0.25"};
}  // namespace

// OGBench cube_env.py, singletask tasks (../shared/manipulation-reference.md §2); z 0.02
// unless stacked (cube-double task5: the second cube on top of the first, z 0.06).
const std::vector<CubeTask>& cube_tasks(int cubes) {
  static const std::vector<CubeTask> single = {
      {{{0.425, 0.1, 0.02}}, {{0.425, -0.1, 0.02}}},
      {{{0.35, 0.0, 0.02}}, {{0.50, 0.0, 0.02}}},
      {{{0.50, 0.0, 0.02}}, {{0.35, 0.0, 0.02}}},
      {{{0.35, -0.2, 0.02}}, {{0.50, 0.2, 0.02}}},
      {{{0.35, 0.2, 0.02}}, {{0.50, -0.2, 0.02}}},
  };
  static const std::vector<CubeTask> dbl = {
      {{{0.425, 0.0, 0.02}, {0.425, -0.1, 0.02}}, {{0.425, 0.0, 0.02}, {0.425, 0.1, 0.02}}},
      {{{0.35, -0.1, 0.02}, {0.50, -0.1, 0.02}}, {{0.35, 0.1, 0.02}, {0.50, 0.1, 0.02}}},
      {{{0.35, 0.0, 0.02}, {0.50, 0.0, 0.02}}, {{0.425, -0.2, 0.02}, {0.425, 0.2, 0.02}}},
      {{{0.425, -0.1, 0.02}, {0.425, 0.1, 0.02}}, {{0.425, 0.1, 0.02}, {0.425, -0.1, 0.02}}},
      {{{0.425, -0.2, 0.02}, {0.425, 0.2, 0.02}}, {{0.425, 0.0, 0.02}, {0.425, 0.0, 0.06}}},
  };
  // cube-triple (cube_env.py:182-269, ../shared/manipulation-reference.md §11): stacks at
  // (0.425, 0.2) with z 0.02 / 0.06 / 0.10.
  static const std::vector<CubeTask> triple = {
      {{{0.35, -0.1, 0.02}, {0.35, 0.1, 0.02}, {0.50, -0.1, 0.02}},
       {{0.35, -0.1, 0.02}, {0.35, 0.1, 0.02}, {0.50, 0.1, 0.02}}},  // task1 single_pnp
      {{{0.35, -0.2, 0.02}, {0.35, 0.0, 0.02}, {0.35, 0.2, 0.02}},
       {{0.50, 0.0, 0.02}, {0.50, 0.2, 0.02}, {0.50, -0.2, 0.02}}},  // task2 triple_pnp
      {{{0.425, 0.2, 0.02}, {0.425, 0.2, 0.06}, {0.425, 0.2, 0.10}},
       {{0.35, -0.1, 0.02}, {0.50, -0.2, 0.02}, {0.50, 0.0, 0.02}}},  // task3 pnp_from_stack
      {{{0.35, 0.0, 0.02}, {0.50, -0.1, 0.02}, {0.50, 0.1, 0.02}},
       {{0.50, -0.1, 0.02}, {0.50, 0.1, 0.02}, {0.35, 0.0, 0.02}}},  // task4 cycle
      {{{0.35, -0.1, 0.02}, {0.50, -0.2, 0.02}, {0.50, 0.0, 0.02}},
       {{0.425, 0.2, 0.02}, {0.425, 0.2, 0.06}, {0.425, 0.2, 0.10}}},  // task5 stack
  };
  if (cubes == 1) return single;
  if (cubes == 2) return dbl;
  if (cubes == 3) return triple;
  throw std::invalid_argument("cube tasks exist for 1, 2 or 3 cubes");
}

std::string cube_mjcf(int cubes) {
  std::ostringstream o;
  for (int i = 0; i < cubes; ++i) {
    // OGBench cube_inner.xml: half-size 0.02, density 1240 (≈ 0.079 kg), solref 0.004 1.
    // Spawn as the XML: (0.3, −0.1 / 0 / 0.1) for three cubes (cube_env.py:516-521), else (0.425, 0.1·i).
    const double x = cubes == 3 ? 0.3 : 0.425, y = cubes == 3 ? 0.1 * (i - 1) : 0.1 * i;
    o << "    <body name=\"cube" << i << "\" pos=\"" << x << ' ' << y << " 0.02\">\n"
      << "      <freejoint name=\"cube" << i << "\"/>\n"
      << "      <geom name=\"cube" << i << "\" type=\"box\" size=\"0.02 0.02 0.02\" density=\"1240\" solref=\"0.004 1\""
      << " contype=\"3\" conaffinity=\"1\" rgba=\"" << kCubeRgba[i] << "\"/>\n"
      << "    </body>\n"
      << "    <body name=\"goal" << i << "\" mocap=\"true\" pos=\"0.425 0 0.02\">\n"
      << "      <geom type=\"box\" size=\"0.02 0.02 0.02\" contype=\"0\" conaffinity=\"0\" rgba=\"" << kGoalRgba[i]
      << "\"/>\n"
      << "    </body>\n";
  }
  return scene_mjcf({"", o.str(), "", 0.002});
}

CubeEnv::CubeEnv(std::string name, MjModelPtr model, CubeTask task, ManipOptions opt)
    : ManipEnv(std::move(name), model, opt, 9 * int(task.goal.size())), task_(std::move(task)) {
  const mjModel* m = this->model();
  for (int i = 0; i < num_cubes(); ++i) {
    const std::string c = "cube" + std::to_string(i), g = "goal" + std::to_string(i);
    const int j = mj_name2id(m, mjOBJ_JOINT, c.c_str()), b = mj_name2id(m, mjOBJ_BODY, c.c_str()),
              gb = mj_name2id(m, mjOBJ_BODY, g.c_str());
    if (j < 0 || b < 0 || gb < 0 || m->body_mocapid[gb] < 0)
      throw std::runtime_error(this->name() + ": the model lacks cube " + std::to_string(i));
    qpos_.push_back(m->jnt_qposadr[j]);
    body_.push_back(b);
    mocap_.push_back(m->body_mocapid[gb]);
  }
}

void CubeEnv::place_objects(std::mt19937_64& rng) {
  // OGBench's task reset: the task's start xy + U(±0.01), yaw U(0, 2π).
  std::uniform_real_distribution<double> jitter(-0.01, 0.01), yaw(0.0, 2 * kPi);
  for (int i = 0; i < num_cubes(); ++i) {
    double p[3] = {task_.start[size_t(i)][0] + jitter(rng), task_.start[size_t(i)][1] + jitter(rng),
                   task_.start[size_t(i)][2]};
    set_free_pose(qpos_[size_t(i)], p, yaw(rng));
  }
  set_goals(task_.goal);
}

void CubeEnv::set_goals(const std::vector<std::array<double, 3>>& goals) {
  for (int i = 0; i < num_cubes() && i < int(goals.size()); ++i)
    for (int k = 0; k < 3; ++k) data()->mocap_pos[3 * mocap_[size_t(i)] + k] = goals[size_t(i)][size_t(k)];
}

void CubeEnv::set_cube(int i, const double pos[3], double yaw) { set_free_pose(qpos_[size_t(i)], pos, yaw); }

void CubeEnv::write_objects(float* out) const {
  for (int i = 0; i < num_cubes(); ++i) write_body_pose(mj_data(), qpos_[size_t(i)], out + 9 * i);
}

int CubeEnv::solved_from_obs(const float* obs) const {
  int solved = 0;
  for (int i = 0; i < num_cubes(); ++i) {
    double p[3];
    read_obs_position(obs + kRobotObs + 9 * i, p);
    const auto& g = task_.goal[size_t(i)];
    solved += std::hypot(p[0] - g[0], p[1] - g[1], p[2] - g[2]) <= kCubeTolerance;
  }
  return solved;
}

void CubeEnv::cube_position(int i, double pos[3]) const {
  for (int k = 0; k < 3; ++k) pos[k] = mj_data()->qpos[qpos_[size_t(i)] + k];
}

double CubeEnv::cube_yaw(int i) const { return quat_yaw(mj_data()->qpos + qpos_[size_t(i)] + 3); }

// The walls keep cubes on the table; a cube below it or far above the workspace means the
// simulation went wrong (or a cube was thrown): the episode ends, flagged.
bool CubeEnv::objects_in_bounds() const {
  for (int i = 0; i < num_cubes(); ++i) {
    double p[3];
    cube_position(i, p);
    if (p[2] < -0.01 || p[2] > 0.6 || p[0] < 0.15 || p[0] > 0.7 || std::abs(p[1]) > 0.45) return false;
  }
  return true;
}

}  // namespace otql::manip
