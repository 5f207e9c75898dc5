// OGBench-style scene tasks (scene-task1..5; OGBench ogbench/manipspace/envs/scene_env.py,
// ../shared/manipulation-reference.md §3): one cube, a drawer, a sliding window and two lock
// buttons on the table. Button 0 locks the drawer, button 1 the window (state 0 locked, 1 free);
// a press (the cap crossing 2 cm down within a control step) toggles that one lock. Success: the
// cube within 4 cm of its goal, both button states, the drawer and the window within 4 cm of
// their goal openings; reward = #solved − 5; 750 steps.
//
// Object observation (21 values after the robot's 7, 28 in all; OGBench's 40 differ only in
// its 19-value UR5e part):
//   [7:16]   cube: position as the pinch's transform, quaternion wxyz, cos/sin yaw
//   [16:20]  button 0 (drawer lock): one-hot state (locked, free), cap height·120, cap velocity
//   [20:24]  button 1 (window lock): likewise
//   [24]     drawer opening q·18 (q ∈ [−0.16, 0], 0 closed), [25] its velocity
//   [26]     window opening q·15 (q ∈ [0, 0.2], 0 closed), [27] its velocity
// Button states and the lock anchors live outside qpos and are part of get_state/set_state.
//
// The lock: OGBench sets the slide's damping to 1e6 in the shared mjModel, which an env here
// cannot do (one const mjModel serves every env and thread). A locked slide here is held by a
// stiff spring-damper to the position where it was locked, applied as a generalized force before
// every physics step (ManipEnv::before_substep). It is explicit, so its gains are bounded by
// stability: with the slide's mass m and dt, kp = m/dt² and kd = 0.5·m/dt keep the semi-implicit
// Euler map's eigenvalues at |λ| = 0.71 (stable up to kp·dt²/m < 4 − 2·kd·dt/m = 3), and hold a
// 100 N pull (the gantry's force limit) to 0.8 mm (drawer, 0.5 kg) / 1.3 mm (window, 0.3 kg).
// A pure damper (OGBench's form) within that bound (kd ≤ m/dt) would let a 100 N pull creep at
// 0.2–0.3 m/s: not a lock. The spring also returns the slide to where it was locked. (Resetting
// a locked slide's q after each control step instead is not physical: the hand moves it within
// the step, then finds itself inside a handle that jumped back.)
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "envs/manip/manip_env.h"

namespace otql::manip {

constexpr int kLockButtons = 2;
constexpr double kLockButtonTop = 0.048;     // cap top at rest (OGBench button z)
constexpr double kLockButtonTravel = 0.024;  // cap range [−travel, 0] (OGBench plunger)
constexpr double kLockButtonPress = -0.02;   // a press: the cap crosses this height downward
constexpr double kLockButtonXY[kLockButtons][2] = {{0.58, -0.05}, {0.58, 0.05}};
constexpr double kSceneCubeTolerance = 0.04;  // OGBench: ‖cube − goal‖ ≤ 0.04
constexpr double kSlideTolerance = 0.04;      // OGBench: |q − goal| ≤ 0.04
// Slides: 0 = drawer (q ∈ [−0.16, 0], moves +y as q decreases), 1 = window (q ∈ [0, 0.2], +x).
constexpr double kDrawerOpen = -0.16, kWindowOpen = 0.2;
constexpr double kSlideLow[2] = {kDrawerOpen, 0.0}, kSlideHigh[2] = {0.0, kWindowOpen};
// The cube's goal inside the closed drawer (OGBench task4/task5); it moves with the drawer.
constexpr double kInDrawer[3] = {0.33, -0.356, 0.066};

// Where the closed fingers hook a slide's handle (the pinch target while dragging), at opening q.
// Drawer: the gap between its front panel and the handle bar; window: the slot between two fins
// on the panel's top edge.
void drawer_handle(double q, double p[3]);
void window_handle(double q, double p[3]);
// The cube's resting place in the drawer's middle at opening q (kInDrawer when closed).
void in_drawer_position(double q, double p[3]);

struct SceneState {
  std::array<double, 3> cube;                // start: xy (z 0.02) jittered at reset; goal: position
  std::array<uint8_t, kLockButtons> buttons;  // 0 locked, 1 free
  double drawer, window;
};
struct SceneTask {
  std::string name;         // OGBench's task name
  std::string instruction;  // in words (the VLA head's prompt)
  SceneState start, goal;
  bool cube_in_drawer() const;  // the goal puts the cube into the drawer
};
const std::vector<SceneTask>& scene_tasks();
std::string scene_mjcf();

class SceneEnv : public ManipEnv {
 public:
  SceneEnv(std::string name, MjModelPtr model, SceneTask task, ManipOptions opt = {});

  int num_subtasks() const override { return 5; }
  int solved_from_obs(const float* obs) const override;
  const SceneTask& task() const { return task_; }
  std::string instruction() const override { return task_.instruction; }

  // Live state for the oracle, the tests and data collection.
  void cube_position(double p[3]) const;
  double cube_yaw() const;
  int cube_qpos() const { return cube_qpos_; }
  int cube_body() const { return cube_body_; }
  bool cube_in_drawer() const;  // inside the drawer's walls (wherever the drawer is)
  double slide(int k) const;     // 0 drawer, 1 window opening
  double slide_velocity(int k) const;
  double cap_height(int k) const;
  const std::array<uint8_t, kLockButtons>& buttons() const { return buttons_; }
  bool locked(int k) const { return buttons_[size_t(k)] == 0; }
  int presses() const { return presses_; }  // presses counted since reset
  // Data collection draws its own starts (qpos set; the caller runs mj_forward).
  void set_cube(const double p[3], double yaw);
  void set_buttons(const std::array<uint8_t, kLockButtons>& b);  // a lock engages where its slide is
  void set_slide(int k, double q);                                 // at rest, re-anchoring its lock

 protected:
  void place_objects(std::mt19937_64& rng) override;
  void write_objects(float* out) const override;
  bool objects_in_bounds() const override;
  void before_control_step() override;
  void after_control_step() override;
  void before_substep() override;
  std::vector<double> extra_state() const override;
  void set_extra_state(const double* s, size_t n) override;
  void decorate(mjvScene& scn) const override;  // locked caps and handles red, free ones white

 private:
  void show_goal();  // the cube's goal ghost (a mocap marker, pictures only)
  SceneTask task_;
  int cube_qpos_ = -1, cube_body_ = -1, goal_mocap_ = -1;
  std::array<int, kLockButtons> cap_qpos_{}, cap_dof_{};
  std::array<std::vector<int>, kLockButtons> lock_geoms_;  // drawn red while locked
  std::array<int, 2> slide_qpos_{}, slide_dof_{};
  std::array<double, 2> kp_{}, kd_{};  // lock gains from each slide's mass (see the header)
  std::array<uint8_t, kLockButtons> buttons_{};
  std::array<double, 2> anchor_{};  // where each locked slide is held
  std::array<double, kLockButtons> pre_{};
  int presses_ = 0;
};

}  // namespace otql::manip
