#include "envs/manip/cube/cube_oracle.h"

namespace otql::manip {

CubeOracle::CubeOracle(CubeEnv& env) : env_(env), seq_(env) {
  for (int i = 0; i < env.num_cubes(); ++i) skills_.emplace_back(env, env.cube_qpos(i), env.cube_body(i));
}

void CubeOracle::set_goals(const std::vector<std::array<double, 3>>& goals) {
  seq_.set_goals(goals);
  active_ = -1;
}

void CubeOracle::set_subtask(int cube, const std::array<double, 3>& target) {
  seq_.set_single(cube, target);
  active_ = cube;
  skills_[size_t(cube)].start(target);
}

bool CubeOracle::act(double a[5]) {
  if (active_ >= 0 && skills_[size_t(active_)].done()) active_ = -1;
  if (active_ < 0) {
    const Subtask s = seq_.next();
    if (s.kind == Subtask::Kind::Cube) {
      active_ = s.index;
      skills_[size_t(s.index)].start(s.target);
    }
  }
  if (active_ < 0) {  // all placed: hold still with the gripper open
    const RobotState s = env_.robot_state();
    hold_still(s, -1, a);
    return false;
  }
  skills_[size_t(active_)].act(a);
  return true;
}

}  // namespace otql::manip
