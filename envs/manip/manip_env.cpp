#include "envs/manip/manip_env.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <stdexcept>

#include "envs/render/offscreen.h"

namespace otql::manip {

namespace {
constexpr double kPi = 3.14159265358979323846;
}

ManipEnv::ManipEnv(std::string name, MjModelPtr model, ManipOptions opt, int object_obs_dim)
    : name_(std::move(name)), model_(std::move(model)), opt_(opt) {
  data_ = make_data(model_.get());
  ids_ = robot_ids(model_.get());
  const double control_dt = 1.0 / opt_.control_hz;
  substeps_ = int(std::lround(control_dt / model_->opt.timestep));
  if (substeps_ < 1 || std::abs(substeps_ * model_->opt.timestep - control_dt) > 1e-9)
    throw std::invalid_argument(name_ + ": control period " + std::to_string(control_dt) +
                                " s is not a multiple of the physics step");
  const int od = kRobotObs + object_obs_dim, ad = opt_.yaw_action ? 5 : 4;
  obs_space_ = {od, std::vector<float>(size_t(od), -10.f), std::vector<float>(size_t(od), 10.f)};
  act_space_ = {ad, std::vector<float>(size_t(ad), -1.f), std::vector<float>(size_t(ad), 1.f)};
  obs_.assign(size_t(od), 0.f);
}

ManipEnv::~ManipEnv() = default;

double ManipEnv::control_hz() const { return 1.0 / (substeps_ * model_->opt.timestep); }

void ManipEnv::enable_pixels(int size, const std::vector<std::string>& cameras, int samples) {
  if (size < 8 || size > 512) throw std::invalid_argument(name_ + ": image size " + std::to_string(size) + " outside [8, 512]");
  if (cameras.empty()) throw std::invalid_argument(name_ + ": pixel observations need at least one camera");
  renderers_.clear(), camera_ids_.clear(), images_.clear();
  for (const auto& c : cameras) {
    const int id = mj_name2id(model_.get(), mjOBJ_CAMERA, c.c_str());
    if (id < 0)
      throw std::invalid_argument(name_ + ": unknown camera '" + c + "' (cameras: " + render::camera_names(model_.get()) + ")");
    camera_ids_.push_back(id);
    images_.emplace_back(size_t(size) * size_t(size) * 3, uint8_t(0));
  }
  // One renderer (OSMesa context) for all cameras of this env.
  renderers_.push_back(std::make_unique<render::OffscreenRenderer>(model_.get(), size, size, samples));
  render_data_ = make_data(model_.get());
  cameras_ = cameras;
  image_size_ = size;
  render_images();
}

// The poses a frame needs, computed on a scratch mjData from this state's positions.
void ManipEnv::sync_render_data(mjData* dst) const {
  const mjModel* m = model_.get();
  const mjData* src = data_.get();
  std::copy(src->qpos, src->qpos + m->nq, dst->qpos);
  std::copy(src->mocap_pos, src->mocap_pos + 3 * m->nmocap, dst->mocap_pos);
  std::copy(src->mocap_quat, src->mocap_quat + 4 * m->nmocap, dst->mocap_quat);
  mj_kinematics(m, dst);
  mj_comPos(m, dst);
  mj_camlight(m, dst);
}

void ManipEnv::write_image(uint8_t* out) const {
  for (const auto& frame : images_) out = std::copy(frame.begin(), frame.end(), out);
}

void ManipEnv::render_images() {
  if (image_size_ == 0) return;
  sync_render_data(render_data_.get());
  const auto hook = [this](mjvScene& scn) { decorate(scn); };
  for (size_t c = 0; c < camera_ids_.size(); ++c)
    renderers_.front()->render(render_data_.get(), camera_ids_[c], images_[c].data(), hook);
}

void ManipEnv::render_picture(const std::string& camera, int size, uint8_t* rgb, int samples) const {
  render::OffscreenRenderer r(model_.get(), size, size, samples);
  auto scratch = make_data(model_.get());
  sync_render_data(scratch.get());
  const int id = camera.empty() || camera == "free" ? -1 : mj_name2id(model_.get(), mjOBJ_CAMERA, camera.c_str());
  if (id < 0 && !(camera.empty() || camera == "free"))
    throw std::invalid_argument(name_ + ": unknown camera '" + camera + "' (cameras: " + render::camera_names(model_.get()) + ")");
  r.render(scratch.get(), id, rgb, [this](mjvScene& scn) { decorate(scn); });
}

void ManipEnv::set_free_pose(int adr, const double pos[3], double yaw) {
  for (int k = 0; k < 3; ++k) data_->qpos[adr + k] = pos[k];
  data_->qpos[adr + 3] = std::cos(yaw / 2), data_->qpos[adr + 4] = 0, data_->qpos[adr + 5] = 0;
  data_->qpos[adr + 6] = std::sin(yaw / 2);
}

void ManipEnv::reset_dynamics(std::mt19937_64& rng) {
  mj_resetData(model_.get(), data_.get());
  std::uniform_real_distribution<double> u(0.0, 1.0);
  double pos[3];
  for (int k = 0; k < 3; ++k)
    pos[k] = opt_.random_arm ? opt_.arm_low[k] + (opt_.arm_high[k] - opt_.arm_low[k]) * u(rng) : opt_.home[k];
  const double yaw = opt_.random_arm && opt_.random_yaw ? -kPi + 2 * kPi * u(rng) : 0.0;
  last_ik_ = place_robot(model_.get(), data_.get(), ids_, ik_, pos, yaw);
  contact_ = 0;
  setpoint_ = placed_setpoint(pos, yaw);
  place_objects(rng);
  mj_forward(model_.get(), data_.get());
  t_ = 0;
  out_of_bounds_ = false;
  observe(obs_.data());
  render_images();
}

// The gym-hil setpoint of a robot just placed at rest: the pose, gripper open, the servo targets
// (ctrl, set by place_robot) at rest on the IK solution.
Setpoint ManipEnv::placed_setpoint(const double pos[3], double yaw) const {
  Setpoint sp{{pos[0], pos[1], pos[2]}, yaw, 0.0};
  for (int k = 0; k < kArmJoints; ++k) sp.target[k] = data_->ctrl[ids_.act_arm + k];
  return sp;
}

RobotState ManipEnv::control_state() const {
  RobotState s = robot_state();
  if (opt_.control == ManipOptions::Control::GymHil) {
    for (int k = 0; k < 3; ++k) s.pos[k] = setpoint_.pos[k];
    s.yaw = setpoint_.yaw;
    s.step = kHilStep;
  }
  return s;
}

void ManipEnv::place_robot_at(const double pos[3], double yaw) {
  for (int k = 0; k < model_->nv; ++k) data_->qvel[k] = 0;
  last_ik_ = place_robot(model_.get(), data_.get(), ids_, ik_, pos, yaw);
  setpoint_ = placed_setpoint(pos, yaw);
  for (int k = 0; k < model_->nq; ++k)
    if (k >= ids_.qpos_arm + kArmJoints && k < ids_.qpos_arm + kArmJoints + 8) data_->qpos[k] = 0;  // gripper open
  contact_ = 0;
  mj_forward(model_.get(), data_.get());
  observe(obs_.data());
  render_images();
}

void ManipEnv::reset(uint64_t seed, float* obs) {
  std::mt19937_64 rng(seed);
  reset_dynamics(rng);
  std::copy(obs_.begin(), obs_.end(), obs);
}

void ManipEnv::observe(float* obs) const {
  const RobotState s = robot_state();
  const mjData* d = data_.get();
  for (int k = 0; k < kArmJoints; ++k) {
    obs[k] = float(d->qpos[ids_.qpos_arm + k]);
    obs[kArmJoints + k] = float(d->qvel[ids_.dof_arm + k]);
  }
  for (int k = 0; k < 3; ++k) obs[12 + k] = float((s.pos[k] - kObsCentre[k]) * kObsPosScale);
  obs[15] = float(std::cos(s.yaw));
  obs[16] = float(std::sin(s.yaw));
  obs[17] = float(s.opening * kObsGripScale);
  obs[18] = float(contact_);
  write_objects(obs + kRobotObs);
}

bool ManipEnv::control_step(const double a_in[5]) {
  double a[5];
  for (int k = 0; k < 5; ++k) a[k] = std::isfinite(a_in[k]) ? std::clamp(a_in[k], -1.0, 1.0) : 0.0;
  const bool hil = opt_.control == ManipOptions::Control::GymHil;
  if (hil) {
    const double a4[4] = {a[0], a[1], a[2], a[4]};
    last_ik_ = apply_setpoint_action(model_.get(), data_.get(), ids_, ik_, setpoint_, a4);
  } else {
    last_ik_ = apply_action(model_.get(), data_.get(), ids_, ik_, a, opt_.yaw_action);
  }
  before_control_step();
  data_->warning[mjWARN_BADQACC].number = 0;
  for (int s = 0; s < substeps_; ++s) {
    before_substep();
    if (hil) {  // servo targets filtered; the arm's bias forces at this substep's state compensated
      filter_servo_targets(data_.get(), ids_, setpoint_, model_->opt.timestep);
      mj_step1(model_.get(), data_.get());
      compensate_arm_bias(model_.get(), data_.get(), ids_);
      mj_step2(model_.get(), data_.get());
    } else {
      mj_step(model_.get(), data_.get());
    }
  }
  mj_rnePostConstraint(model_.get(), data_.get());  // contact forces (cfrc_ext), as OGBench's step
  contact_ = ::otql::manip::gripper_contact(data_.get(), ids_);
  // mj_step leaves the kinematics (site and body poses) at the last substep's start; OGBench reads
  // the pinch from them, one substep (2 ms) old. They are brought to the current qpos here, so that
  // the observation, the next action's targets and a state restored by set_state (mj_forward)
  // agree exactly (deviation: docs/manipulation.md).
  mj_kinematics(model_.get(), data_.get());
  after_control_step();
  bool finite = true;
  for (int k = 0; k < model_->nq && finite; ++k) finite = std::isfinite(data_->qpos[k]);
  out_of_bounds_ = finite && !objects_in_bounds();
  observe(obs_.data());
  render_images();
  return finite && data_->warning[mjWARN_BADQACC].number == 0 && !out_of_bounds_;
}

StepResult ManipEnv::step(const float* action, float* obs) {
  StepResult r;
  // "pre" timing: the reward of the observation the action is taken in.
  const int solved = solved_from_obs(obs_.data());
  double a[5] = {0, 0, 0, 0, 0};
  if (opt_.yaw_action) {
    for (int k = 0; k < 5; ++k) a[k] = action[k];
  } else {
    a[0] = action[0], a[1] = action[1], a[2] = action[2], a[4] = action[3];
  }
  const bool ok = control_step(a);
  ++t_;
  std::copy(obs_.begin(), obs_.end(), obs);
  r.unstable = !ok && !out_of_bounds_;
  r.success = ok && solved == num_subtasks();
  r.reward = double(solved - num_subtasks());
  r.terminated = r.success || !ok;  // an unstable state or an object off the table ends it, flagged
  r.truncated = !r.terminated && t_ >= opt_.max_steps;
  return r;
}

bool ManipEnv::success_from_obs(const float* obs) const { return solved_from_obs(obs) == num_subtasks(); }

double ManipEnv::reward_from_obs(const float* obs) const { return double(solved_from_obs(obs) - num_subtasks()); }

double ManipEnv::progress_from_obs(const float* obs) const { return double(solved_from_obs(obs)) / num_subtasks(); }

// Everything that decides the future: positions, velocities, the solver's warm start, the
// servo targets and applied forces, mocap poses (goal markers, the microwave's cabinet: a
// reset of mjData would put them back at the model's defaults), time, the step counter, and
// the family's own state.
std::vector<double> ManipEnv::get_state() const {
  const mjModel* m = model_.get();
  const mjData* d = data_.get();
  std::vector<double> s;
  s.reserve(size_t(m->nq + 3 * m->nv + m->nu + 7 * m->nmocap + kScalarState) + 16);
  s.insert(s.end(), d->qpos, d->qpos + m->nq);
  s.insert(s.end(), d->qvel, d->qvel + m->nv);
  s.insert(s.end(), d->qacc_warmstart, d->qacc_warmstart + m->nv);
  s.insert(s.end(), d->qfrc_applied, d->qfrc_applied + m->nv);
  s.insert(s.end(), d->ctrl, d->ctrl + m->nu);
  s.insert(s.end(), d->mocap_pos, d->mocap_pos + 3 * m->nmocap);
  s.insert(s.end(), d->mocap_quat, d->mocap_quat + 4 * m->nmocap);
  s.push_back(d->time);
  s.push_back(double(t_));
  s.push_back(contact_);
  s.insert(s.end(), {setpoint_.pos[0], setpoint_.pos[1], setpoint_.pos[2], setpoint_.yaw, setpoint_.grip});
  s.insert(s.end(), setpoint_.target, setpoint_.target + kArmJoints);
  s.insert(s.end(), setpoint_.servo_vel, setpoint_.servo_vel + kArmJoints);
  const auto extra = extra_state();
  s.insert(s.end(), extra.begin(), extra.end());
  return s;
}

void ManipEnv::set_state(const std::vector<double>& s) {
  const mjModel* m = model_.get();
  mjData* d = data_.get();
  const size_t base = size_t(m->nq + 3 * m->nv + m->nu + 7 * m->nmocap + kScalarState), extra = extra_state().size();
  if (s.size() != base + extra)
    throw std::invalid_argument(name_ + ": env state has " + std::to_string(s.size()) + " values, expected " +
                                std::to_string(base + extra));
  mj_resetData(m, d);
  const double* p = s.data();
  std::copy(p, p + m->nq, d->qpos), p += m->nq;
  std::copy(p, p + m->nv, d->qvel), p += m->nv;
  const double* warm = p;
  p += m->nv;
  std::copy(p, p + m->nv, d->qfrc_applied), p += m->nv;
  std::copy(p, p + m->nu, d->ctrl), p += m->nu;
  std::copy(p, p + 3 * m->nmocap, d->mocap_pos), p += 3 * m->nmocap;
  std::copy(p, p + 4 * m->nmocap, d->mocap_quat), p += 4 * m->nmocap;
  set_extra_state(p + kScalarState, extra);
  mj_forward(m, d);
  std::copy(warm, warm + m->nv, d->qacc_warmstart);
  d->time = p[0];
  t_ = int(p[1]);
  contact_ = p[2];
  setpoint_ = Setpoint{{p[3], p[4], p[5]}, p[6], p[7]};
  std::copy(p + 8, p + 8 + kArmJoints, setpoint_.target);
  std::copy(p + 8 + kArmJoints, p + 8 + 2 * kArmJoints, setpoint_.servo_vel);
  out_of_bounds_ = false;
  observe(obs_.data());
  render_images();
}

void ManipEnv::set_extra_state(const double*, size_t n) {
  if (n != 0) throw std::logic_error(name_ + ": unexpected extra state");
}

void write_body_pose(const mjData* d, int adr, float* out) {
  const double* q = d->qpos + adr;
  for (int k = 0; k < 3; ++k) out[k] = float((q[k] - kObsCentre[k]) * kObsPosScale);
  for (int k = 0; k < 4; ++k) out[3 + k] = float(q[3 + k]);
  const double yaw = quat_yaw(q + 3);
  out[7] = float(std::cos(yaw));
  out[8] = float(std::sin(yaw));
}

void read_obs_position(const float* block, double pos[3]) {
  for (int k = 0; k < 3; ++k) pos[k] = double(block[k]) / kObsPosScale + kObsCentre[k];
}

double quat_yaw(const double q[4]) {
  return std::atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] * q[2] + q[3] * q[3]));
}

}  // namespace otql::manip
