// Following a plan open loop in time (OGBench PlanOracle, plan_oracle.py:95-125): the plan's
// samples plus temporally correlated noise, and the action at sim time t:
//   idx = floor((t − t_start + 1e-7) / dt); at idx ≥ N − 1 the last sample is held and the
//   plan is done (the action that uses it is still taken);
//   action = (plan[idx] − [pinch xyz, pinch yaw, opening]) / [0.05, 0.05, 0.05, 0.3, 1],
//   clipped to ±1 (normalize_action, manipspace_env.py:153-156). The yaw error is not wrapped:
//   a plan yaw that crosses ±π makes the hand turn the long way, as OGBench's.
#pragma once

#include <random>
#include <vector>

#include "envs/manip/plan/keyframes.h"
#include "envs/manip/robot/robot.h"

namespace otql::manip::plan {

constexpr double kControlDt = 0.05;  // plan sample period = the control step (manipspace_env.py:27)
using ::otql::manip::kActionScale;  // the robot's action scale (robot/robot.h)
constexpr double kIndexEps = 1e-7;  // plan_oracle.py:112

// Adds noise N(0, 1)·kActionScale·level per sample and dimension (drawn sample by sample),
// smoothed along time per dimension by gaussian_filter1d(σ = smoothing), to the absolute plan
// (xyz, yaw and g; plan_oracle.py:96-99). level ≤ 0: nothing drawn, plan unchanged.
void add_plan_noise(std::vector<Sample>& plan, double level, double smoothing, std::mt19937_64& rng);

// OGBench's noise defaults for the play data (generate_manipspace.py:25-26).
struct PlanNoise {
  double level = 0.1;      // --noise
  double smoothing = 0.5;  // --noise_smoothing (σ in samples)
};
// The keyframes sampled every kControlDt with the noise added (compute_plan, plan_oracle.py:65-101).
std::vector<Sample> build_plan(const std::vector<Keyframe>& k, const PlanNoise& noise, std::mt19937_64& rng);

// What the follower reads of the robot each step.
struct Effector {
  double pos[3];
  double yaw;
  double opening;  // 0 open … 1 closed
};

class PlanFollower {
 public:
  // `clean`: the same plan without its noise (optional: for the noiseless action, analysis only).
  void start(std::vector<Sample> plan, double t_start, std::vector<Sample> clean = {});
  bool active() const { return !plan_.empty(); }
  bool done() const { return done_; }
  // The action for sim time t; marks the plan done when it uses the last sample.
  void action(const Effector& e, double t, double a[5]);
  // The action the noiseless plan would give now (the clean plan; the noisy one if none was given).
  void noiseless_action(const Effector& e, double t, double a[5]) const;
  const std::vector<Sample>& samples() const { return plan_; }
  int index(double t) const;  // the plan index for time t (unclamped)

 private:
  int clamped_index(double t) const;
  std::vector<Sample> plan_, clean_;
  double t_start_ = 0;
  bool done_ = false;
};

}  // namespace otql::manip::plan
