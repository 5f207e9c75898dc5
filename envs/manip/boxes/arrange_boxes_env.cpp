#include "envs/manip/boxes/arrange_boxes_env.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <utility>

namespace otql::manip {

namespace {
const char* kBoxRgba[kArrangeBoxes] = {"0.85 0.2 0.2 1", "0.2 0.35 0.9 1"};
const char* kPadRgba[kArrangeBoxes] = {"0.95 0.55 0.55 1", "0.55 0.65 0.95 1"};
}  // namespace

std::array<double, 3> pad_centre(int box) { return {0.5, box == 0 ? -0.15 : 0.15, 0.0}; }

std::string arrange_boxes_mjcf() {
  std::ostringstream o;
  for (int i = 0; i < kArrangeBoxes; ++i) {
    const auto p = pad_centre(i);
    // Pads are markings: flush with the table, no collision (gym-hil's pads sit at z 0).
    o << "    <geom name=\"pad" << i << "\" type=\"box\" pos=\"" << p[0] << " " << p[1]
      << " 0.0005\" size=\"0.05 0.05 0.0005\" contype=\"0\" conaffinity=\"0\" rgba=\"" << kPadRgba[i] << "\"/>\n"
      << "    <body name=\"box" << i << "\" pos=\"0.35 " << (i == 0 ? -0.1 : 0.1) << " 0.02\">\n"
      << "      <freejoint name=\"box" << i << "\"/>\n"
      << "      <geom name=\"box" << i << "\" type=\"box\" size=\"0.02 0.02 0.02\" mass=\"0.1\" contype=\"3\" conaffinity=\"1\""
      << " rgba=\"" << kBoxRgba[i] << "\"/>\n"
      << "    </body>\n";
  }
  return scene_mjcf({"", o.str(), "", 0.002, 5});  // noslip_iterations 5 (gym-hil mujoco_gym_env.py)
}

ArrangeBoxesEnv::ArrangeBoxesEnv(std::string name, MjModelPtr model, ManipOptions opt)
    : ManipEnv(std::move(name), model, opt, 9 * kArrangeBoxes) {
  for (int i = 0; i < kArrangeBoxes; ++i) {
    const std::string n = "box" + std::to_string(i);
    const int j = mj_name2id(this->model(), mjOBJ_JOINT, n.c_str()), b = mj_name2id(this->model(), mjOBJ_BODY, n.c_str());
    if (j < 0 || b < 0) throw std::runtime_error(this->name() + ": the model lacks " + n);
    qpos_[size_t(i)] = this->model()->jnt_qposadr[j];
    body_[size_t(i)] = b;
  }
}

// gym-hil's reset (panda_arrange_boxes_gym_env.py): every box at x 0.3, z 0.02, upright, the y of
// its slot from a random permutation of gym-hil's five slots (y −0.3 … 0.3 by 0.15); the two
// boxes take the permutation's first two (20 distinct starts).
void ArrangeBoxesEnv::place_objects(std::mt19937_64& rng) {
  std::array<int, kBoxSlots> slot{};
  for (int i = 0; i < kBoxSlots; ++i) slot[size_t(i)] = i;
  for (int i = kBoxSlots - 1; i > 0; --i) {  // Fisher-Yates
    const int j = int(std::uniform_int_distribution<int>(0, i)(rng));
    std::swap(slot[size_t(i)], slot[size_t(j)]);
  }
  for (int i = 0; i < kArrangeBoxes; ++i) {
    const double p[3] = {kBoxStartX, kBoxSlotY[slot[size_t(i)]], 0.02};
    set_free_pose(qpos_[size_t(i)], p, 0.0);
  }
}

void ArrangeBoxesEnv::write_objects(float* out) const {
  for (int i = 0; i < kArrangeBoxes; ++i) write_body_pose(mj_data(), qpos_[size_t(i)], out + 9 * i);
}

void ArrangeBoxesEnv::box_position(int i, double pos[3]) const {
  for (int k = 0; k < 3; ++k) pos[k] = mj_data()->qpos[qpos_[size_t(i)] + k];
}

bool ArrangeBoxesEnv::box_placed(int i, double tolerance) const {
  double p[3];
  box_position(i, p);
  const auto c = pad_centre(i);
  return std::hypot(p[0] - c[0], p[1] - c[1], p[2] - c[2]) < tolerance;
}

namespace {
int boxes_on_pads(const float* obs) {
  int placed = 0;
  for (int i = 0; i < kArrangeBoxes; ++i) {
    double p[3];
    read_obs_position(obs + kRobotObs + 9 * i, p);
    const auto c = pad_centre(i);
    placed += std::hypot(p[0] - c[0], p[1] - c[1], p[2] - c[2]) < kPadTolerance;
  }
  return placed;
}
}  // namespace

int ArrangeBoxesEnv::solved_from_obs(const float* obs) const { return boxes_on_pads(obs) == kArrangeBoxes ? 1 : 0; }

double ArrangeBoxesEnv::progress_from_obs(const float* obs) const { return double(boxes_on_pads(obs)) / kArrangeBoxes; }

bool ArrangeBoxesEnv::objects_in_bounds() const {
  for (int i = 0; i < kArrangeBoxes; ++i) {
    double p[3];
    box_position(i, p);
    // gym-hil ends an episode when a box leaves x [−0.05, 0.85] × y [−0.5, 0.5].
    if (p[2] < -0.01 || p[0] < -0.05 || p[0] > 0.85 || std::abs(p[1]) > 0.5) return false;
  }
  return true;
}

}  // namespace otql::manip
