#include "envs/manip/puzzle/puzzle_env.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <sstream>
#include <stdexcept>

namespace otql::manip {

namespace {
constexpr double kRowX[3] = {0.325, 0.425, 0.525}, kColY[3] = {-0.1, 0.0, 0.1};

Board rows(const char* a, const char* b, const char* c) {
  Board out{};
  const char* r[3] = {a, b, c};
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j) out[size_t(3 * i + j)] = uint8_t(r[i][j] == '1');
  return out;
}
}  // namespace

// OGBench puzzle_env.py singletask tasks (../shared/manipulation-reference.md §4).
const std::vector<PuzzleTask>& puzzle_tasks() {
  static const std::vector<PuzzleTask> t = {
      {rows("000", "000", "000"), rows("110", "101", "011")},
      {rows("111", "111", "111"), rows("011", "111", "111")},
      {rows("010", "111", "010"), rows("101", "010", "101")},
      {rows("010", "101", "010"), rows("111", "111", "111")},
      {rows("111", "111", "111"), rows("101", "101", "101")},
  };
  return t;
}

void button_position(int k, double pos[3]) {
  pos[0] = kRowX[k / 3], pos[1] = kColY[k % 3], pos[2] = kButtonTop;
}

std::string puzzle_mjcf() {
  std::ostringstream o;
  for (int k = 0; k < kButtons; ++k) {
    double p[3];
    button_position(k, p);
    // The cap rests against its upper limit: the spring's reference sits 5 mm above it, so it
    // pushes up with 1 N (the cap weighs 0.2 N) and a full press takes ~6 N.
    o << "    <geom name=\"housing" << k << "\" type=\"box\" pos=\"" << p[0] << " " << p[1]
      << " 0.012\" size=\"0.04 0.04 0.012\" contype=\"0\" conaffinity=\"0\" rgba=\"0.3 0.3 0.32 1\"/>\n"
      << "    <body name=\"button" << k << "\" pos=\"" << p[0] << " " << p[1] << " " << kButtonTop - 0.01 << "\">\n"
      << "      <joint name=\"button" << k << "\" type=\"slide\" axis=\"0 0 1\" limited=\"true\" range=\"-"
      << kButtonTravel << " 0\" stiffness=\"200\" springref=\"0.005\" damping=\"1\"/>\n"
      << "      <geom name=\"button" << k
      << "\" type=\"box\" size=\"0.03 0.03 0.01\" mass=\"0.02\" contype=\"1\" conaffinity=\"1\" rgba=\"0.9 0.9 0.9 1\"/>\n"
      << "    </body>\n";
  }
  return scene_mjcf({"", o.str(), "", 0.002});
}

void press(Board& b, int k) {
  const int i = k / 3, j = k % 3;
  b[size_t(k)] ^= 1;
  if (i > 0) b[size_t(k - 3)] ^= 1;
  if (i < 2) b[size_t(k + 3)] ^= 1;
  if (j > 0) b[size_t(k - 1)] ^= 1;
  if (j < 2) b[size_t(k + 1)] ^= 1;
}

std::vector<int> solve_lights_out(const Board& from, const Board& to) {
  std::vector<int> best;
  bool found = false;
  for (int mask = 0; mask < (1 << kButtons); ++mask) {
    if (found && __builtin_popcount(unsigned(mask)) >= int(best.size())) continue;
    Board b = from;
    for (int k = 0; k < kButtons; ++k)
      if (mask >> k & 1) press(b, k);
    if (b != to) continue;
    best.clear();
    for (int k = 0; k < kButtons; ++k)
      if (mask >> k & 1) best.push_back(k);
    found = true;
  }
  if (!found) throw std::logic_error("lights out: no solution (the 3x3 game is always solvable)");
  return best;
}

PuzzleEnv::PuzzleEnv(std::string name, MjModelPtr model, PuzzleTask task, ManipOptions opt)
    : ManipEnv(std::move(name), model, opt, 4 * kButtons), task_(task) {
  for (int k = 0; k < kButtons; ++k) {
    const std::string n = "button" + std::to_string(k);
    const int j = mj_name2id(this->model(), mjOBJ_JOINT, n.c_str());
    if (j < 0) throw std::runtime_error(this->name() + ": the model lacks " + n);
    qpos_[size_t(k)] = this->model()->jnt_qposadr[j];
    dof_[size_t(k)] = this->model()->jnt_dofadr[j];
    geom_[size_t(k)] = mj_name2id(this->model(), mjOBJ_GEOM, n.c_str());
  }
}

void PuzzleEnv::decorate(mjvScene& scn) const {
  for (int i = 0; i < scn.ngeom; ++i) {
    mjvGeom& g = scn.geoms[i];
    if (g.objtype != mjOBJ_GEOM) continue;
    for (int k = 0; k < kButtons; ++k)
      if (g.objid == geom_[size_t(k)]) {
        const float on[4] = {1.0f, 0.8f, 0.15f, 1.f}, off[4] = {0.35f, 0.35f, 0.4f, 1.f};
        std::copy(board_[size_t(k)] ? on : off, (board_[size_t(k)] ? on : off) + 4, g.rgba);
      }
  }
}

double PuzzleEnv::cap_height(int k) const { return mj_data()->qpos[qpos_[size_t(k)]]; }

void PuzzleEnv::place_objects(std::mt19937_64&) {
  board_ = task_.start;
  presses_ = 0;
}

void PuzzleEnv::write_objects(float* out) const {
  for (int k = 0; k < kButtons; ++k) {
    out[4 * k + 0] = float(board_[size_t(k)] == 0);
    out[4 * k + 1] = float(board_[size_t(k)] == 1);
    out[4 * k + 2] = float(cap_height(k) * 120.0);
    out[4 * k + 3] = float(mj_data()->qvel[dof_[size_t(k)]]);
  }
}

int PuzzleEnv::solved_from_obs(const float* obs) const {
  int solved = 0;
  for (int k = 0; k < kButtons; ++k) {
    const bool on = obs[kRobotObs + 4 * k + 1] > 0.5f;
    solved += on == (task_.goal[size_t(k)] == 1);
  }
  return solved;
}

void PuzzleEnv::before_control_step() {
  for (int k = 0; k < kButtons; ++k) pre_[size_t(k)] = cap_height(k);
}

// A press counts once per control step: the cap was above the press height before the step
// and at or below it after (OGBench's rule).
void PuzzleEnv::after_control_step() {
  for (int k = 0; k < kButtons; ++k)
    if (pre_[size_t(k)] > kButtonPress && cap_height(k) <= kButtonPress) {
      press(board_, k);
      ++presses_;
    }
}

std::vector<double> PuzzleEnv::extra_state() const {
  std::vector<double> s(board_.begin(), board_.end());
  s.push_back(double(presses_));
  return s;
}

void PuzzleEnv::set_extra_state(const double* s, size_t n) {
  if (n != kButtons + 1) throw std::invalid_argument(name() + ": bad puzzle state");
  for (int k = 0; k < kButtons; ++k) {
    if (s[k] != 0 && s[k] != 1) throw std::invalid_argument(name() + ": button states must be 0 or 1");
    board_[size_t(k)] = uint8_t(s[k]);
  }
  presses_ = int(s[kButtons]);
}

}  // namespace otql::manip
