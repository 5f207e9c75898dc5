// The base of every manipulation task: the UR5e + 2F-85 robot (robot/robot.h) on a table, a
// control loop of `substeps` physics steps per action, OGBench's single-task reward and timing,
// exact state save/restore. A task family (cube/, puzzle/, ...) adds its objects, their reset,
// their part of the observation and its subtask tests.
//
// Observation (state mode), robot part first (19 values, OGBench manipspace_env.py:380-395):
//   [0:6]   arm joint positions        [6:12] arm joint velocities
//   [12:15] pinch position, (p − [0.425, 0, 0])·10
//   [15:17] cos yaw, sin yaw of the pinch
//   [17]    gripper opening·3 (0 open … 3 closed)
//   [18]    gripper contact, clip(‖right pad's contact force‖/50, 0, 1)
// then the family's object part (see each family's header).
//
// Reward and timing (OGBench single-task, "pre"): the reward of a step is (#subtasks solved −
// #subtasks) of the observation the action is taken in, computed from that observation's floats,
// so online transitions and the offline relabelling of stored observations agree bit for bit;
// success = all solved, which ends the episode after that step (reward 0).
#pragma once

#include <memory>
#include <random>
#include <string>
#include <vector>

#include "envs/env.h"
#include "envs/manip/robot/robot.h"
#include "envs/mujoco_model.h"

namespace otql::render {
class OffscreenRenderer;
}

namespace otql::manip {

constexpr int kRobotObs = 19;

struct ManipOptions {
  int control_hz = 20;   // 20 for the OGBench-style families, 10 for the LeRobot-style tasks
  int max_steps = 200;
  bool yaw_action = true;  // false: 4-D actions (Δxyz, grip), the yaw held
  // The reset's random pinch pose (OGBench's arm sampling box, manipspace_env.py:66), reached by IK
  // from the home joints.
  double arm_low[3] = {0.25, -0.35, 0.20}, arm_high[3] = {0.60, 0.35, 0.35};
  bool random_yaw = true;  // yaw ~ U(−π, π) at reset; else 0
  // OGBench's controller (measured pose + Δ), or gym-hil's integrated setpoint with gravity
  // compensation (robot.h: apply_setpoint_action); the latter takes 4-D actions.
  enum class Control { OGBench, GymHil } control = Control::OGBench;
  // LeRobot-style tasks start from a fixed pinch pose instead (gym-hil resets to its home q).
  bool random_arm = true;
  double home[3] = {0.35, 0.0, 0.25};
};

class ManipEnv : public Env {
 public:
  ManipEnv(std::string name, MjModelPtr model, ManipOptions opt, int object_obs_dim);
  ~ManipEnv() override;

  std::string name() const override { return name_; }
  const BoxSpace& observation_space() const override { return obs_space_; }
  const BoxSpace& action_space() const override { return act_space_; }
  int max_episode_steps() const override { return opt_.max_steps; }
  double control_hz() const override;
  void reset(uint64_t seed, float* obs) override;
  StepResult step(const float* action, float* obs) override;
  bool success_from_obs(const float* obs) const override;
  double reward_from_obs(const float* obs) const override;
  double progress_from_obs(const float* obs) const override;
  std::vector<double> get_state() const override;
  void set_state(const std::vector<double>& state) override;
  const mjModel* mj_model() const override { return model_.get(); }
  const mjData* mj_data() const override { return data_.get(); }

  // For oracles and tests.
  const RobotIds& robot() const { return ids_; }
  RobotState robot_state() const { return read_robot(model_.get(), data_.get(), ids_); }
  double gripper_contact() const { return contact_; }  // the observed contact value
  const IkResult& last_ik() const { return last_ik_; }  // of the last reset or control step
  const Setpoint& setpoint() const { return setpoint_; }  // gym-hil control only
  // The pose the next action is added to: the measured pinch (OGBench's control) or the
  // integrated setpoint (gym-hil's). Experts servo from it (pick_place.h: servo_action).
  RobotState control_state() const;
  DiffIk& ik() { return ik_; }
  // Puts the arm at rest with the pinch at `pos` and `yaw` (IK from the home joints), the gripper
  // open, the objects where they are (tests, and the family resets of LeRobot-style tasks).
  void place_robot_at(const double pos[3], double yaw);
  mjData* data() { return data_.get(); }
  const ManipOptions& options() const { return opt_; }
  int substeps() const { return substeps_; }
  // The number of subtasks and how many a stored observation solves.
  virtual int num_subtasks() const = 0;
  virtual int solved_from_obs(const float* obs) const = 0;
  // Dynamics only (no reward, no time limit): one control step from a 5-D action (clipped);
  // false if the simulator became unstable or an object left the workspace.
  bool control_step(const double a[5]);
  void observe(float* obs) const;
  // A reset of the objects only (dataset collection draws its own starts): the hand goes to a
  // random pose, the family places its objects.
  void reset_dynamics(std::mt19937_64& rng);
  bool last_step_out_of_bounds() const { return out_of_bounds_; }

  // Pixel observations (obs_mode: pixels): every listed camera ("front", "wrist") is rendered
  // at size×size RGB uint8 after each reset and step, next to the state observation, from a
  // copy of the state (rendering never changes the dynamics). `samples`: anti-aliasing.
  void enable_pixels(int size, const std::vector<std::string>& cameras, int samples = 0) override;
  int64_t image_bytes() const override { return int64_t(images_.size()) * image_size_ * image_size_ * 3; }
  void write_image(uint8_t* out) const override;
  int image_size() const { return image_size_; }
  const std::vector<std::string>& cameras() const { return cameras_; }
  const uint8_t* image(int camera) const { return images_[size_t(camera)].data(); }
  void render_images();  // re-renders (after objects were placed by hand)
  // A picture of the current state (docs, `otql render`).
  void render_picture(const std::string& camera, int size, uint8_t* rgb, int samples = -1) const;
  // The task's language instruction (for the VLA head).
  virtual std::string instruction() const { return ""; }

 protected:
  // Family hooks.
  virtual void place_objects(std::mt19937_64& rng) = 0;      // the task's start (qpos set, no forward)
  virtual void write_objects(float* out) const = 0;          // object_obs_dim values
  virtual bool objects_in_bounds() const { return true; }
  virtual void before_control_step() {}                      // e.g. remember button heights
  virtual void after_control_step() {}                       // e.g. toggle pressed buttons
  virtual void before_substep() {}                           // before each mj_step, e.g. lock forces
  virtual std::vector<double> extra_state() const { return {}; }  // state outside mjData
  virtual void set_extra_state(const double* s, size_t n);
  // Edits the abstract scene before drawing (state outside the model, e.g. button lights).
  virtual void decorate(mjvScene&) const {}

  const mjModel* model() const { return model_.get(); }
  // Writes a free joint's pose (position + yaw about z, level).
  void set_free_pose(int qpos_adr, const double pos[3], double yaw);

 private:
  std::string name_;
  MjModelPtr model_;
  MjDataPtr data_;
  ManipOptions opt_;
  RobotIds ids_;
  DiffIk ik_;
  IkResult last_ik_;
  double contact_ = 0;  // gripper_contact after the last step (cfrc_ext is not kept in the state)
  Setpoint setpoint_;   // gym-hil control's integrated target
  // time, step counter, contact, setpoint pose and grip (5), its servo targets' goal and rate (12)
  static constexpr int kScalarState = 8 + 2 * kArmJoints;
  Setpoint placed_setpoint(const double pos[3], double yaw) const;
  BoxSpace obs_space_, act_space_;
  int substeps_ = 25;
  int t_ = 0;
  bool out_of_bounds_ = false;
  std::vector<float> obs_;  // the current observation (the pre-step reward is computed from it)
  void sync_render_data(mjData* dst) const;
  int image_size_ = 0;
  std::vector<std::string> cameras_;
  std::vector<int> camera_ids_;
  std::vector<std::unique_ptr<render::OffscreenRenderer>> renderers_;
  MjDataPtr render_data_;
  std::vector<std::vector<uint8_t>> images_;
};

// Writes a free body's observation block (OGBench's cube layout, 9 values): position as the
// pinch's transform, quaternion wxyz, cos/sin of the yaw.
void write_body_pose(const mjData* d, int qpos_adr, float* out);
// The position of a body block written by write_body_pose, back in world coordinates.
void read_obs_position(const float* block, double pos[3]);
// Yaw of a unit quaternion (w, x, y, z) about z.
double quat_yaw(const double q[4]);

}  // namespace otql::manip
