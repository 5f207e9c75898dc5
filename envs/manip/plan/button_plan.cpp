// Button press (OGBench oracles/plan/button_plan.py:11-44).
#include <cmath>

#include "envs/manip/plan/poses.h"
#include "envs/manip/plan/skill_plans.h"

namespace otql::manip::plan {

std::vector<Keyframe> button_keyframes(const ButtonPlanInput& in, std::mt19937_64& rng, double dt) {
  std::uniform_real_distribution<double> pm(-1.0, 1.0);
  const Pose start = above(in.button, 0.06);   // button_plan.py:15: press_start 0.06 above the top
  const Pose press = above(in.button, -0.025);  // :16: press 0.025 below it
  const double d = std::hypot(in.effector.pos[0] - start.pos[0], in.effector.pos[1] - start.pos[1],
                              in.effector.pos[2] - start.pos[2]);
  // Times (:22-30): press_start dt·(0.5 + 4·distance), then +0.8 dt, +0.8 dt, +1.25 dt; each
  // non-initial time ±10 % of a segment.
  const double t1 = dt * (0.5 + d * 4), t2 = t1 + dt * 0.8, t3 = t2 + dt * 0.8, t4 = t3 + dt * 1.25;
  // Grasps (:33-42): closed from press_start to press_end, open at both ends; the puzzle's
  // always closed.
  const double c = 1.0, o = in.always_closed ? 1.0 : 0.0;
  std::vector<Keyframe> k = {{0.0, in.effector, o}, {t1, start, c}, {t2, press, c}, {t3, start, c}, {t4, in.final, o}};
  for (size_t i = 1; i < k.size(); ++i) k[i].t += pm(rng) * dt * 0.1;
  return k;
}

}  // namespace otql::manip::plan
