#include "envs/locomotion/walker_xy.h"

#include <mujoco/mujoco.h>

#include <algorithm>
#include <cmath>
#include <random>
#include <stdexcept>

#include "envs/locomotion/ant.h"
#include "envs/locomotion/humanoid.h"

namespace otql::locomotion {

double tolerance_gaussian(double x, double lower, double margin, double value_at_margin) {
  if (x >= lower) return 1.0;
  const double d = (lower - x) / margin, scale = std::sqrt(-2 * std::log(value_at_margin));
  return std::exp(-0.5 * (d * scale) * (d * scale));
}

double tolerance_linear(double x, double lower, double margin) {
  if (x >= lower) return 1.0;
  const double d = (lower - x) / margin;  // value_at_margin 0: scale 1
  return std::abs(d) < 1 ? 1 - d : 0.0;
}

WalkerXYEnv::WalkerXYEnv(Walker walker)
    : walker_(walker), model_(walker == Walker::Ant ? ant_model() : humanoid_model()), data_(make_data(model_.get())) {
  obs_space_.dim = walker_ == Walker::Ant ? (kAntQpos - 2) + kAntQvel + 2 : (kHumanoidObs - 2) + 2;
  obs_space_.low.assign(size_t(obs_space_.dim), -INFINITY);
  obs_space_.high.assign(size_t(obs_space_.dim), INFINITY);
  act_space_.dim = model_->nu;
  act_space_.low.assign(size_t(model_->nu), -1.f);
  act_space_.high.assign(size_t(model_->nu), 1.f);
}

void WalkerXYEnv::draw_direction() {
  std::mt19937_64 rng(seed_ * 0x9E3779B97F4A7C15ull + uint64_t(draws_) * 0xBF58476D1CE4E5B9ull + 1);
  std::normal_distribution<double> n(0, 1);
  double a = n(rng), b = n(rng), len = std::hypot(a, b);
  if (len < 1e-12) a = 1, b = 0, len = 1;
  z_[0] = a / len, z_[1] = b / len;
  ++draws_;
}

void WalkerXYEnv::reset(uint64_t seed, float* obs) {
  seed_ = seed, draws_ = 0, t_ = 0;
  std::mt19937_64 rng(seed);
  if (walker_ == Walker::Ant) {
    ant_reset(model_.get(), data_.get(), rng);
  } else {
    humanoid_reset(model_.get(), data_.get(), rng);
    auto* d = data_.get();  // the online reset leaves qvel at zero
    for (int k = 0; k < model_->nv; ++k) d->qvel[k] = 0;
    mj_forward(model_.get(), d);
  }
  draw_direction();
  write_obs(obs);
}

void WalkerXYEnv::write_obs(float* obs) const {
  const auto* d = data_.get();
  int o = 0;
  if (walker_ == Walker::Ant) {
    for (int k = 2; k < kAntQpos; ++k) obs[o++] = float(d->qpos[k]);
    for (int k = 0; k < kAntQvel; ++k) obs[o++] = float(d->qvel[k]);
  } else {
    float full[kHumanoidObs];
    humanoid_observe(model_.get(), d, full);
    for (int k = 2; k < kHumanoidObs; ++k) obs[o++] = full[k];
  }
  obs[o++] = float(z_[0]);
  obs[o++] = float(z_[1]);
}

StepResult WalkerXYEnv::step(const float* action, float* obs) {
  auto* d = data_.get();
  const double x0 = d->qpos[0], y0 = d->qpos[1];
  const bool ant = walker_ == Walker::Ant;
  const bool stable = ant ? ant_physics_step(model_.get(), d, action) : humanoid_physics_step(model_.get(), d, action);
  StepResult r;
  const double along = (d->qpos[0] - x0) * z_[0] + (d->qpos[1] - y0) * z_[1];
  if (!stable) {
    r.reward = 0;
  } else if (ant) {
    r.reward = along;
  } else {
    const double head_z = d->xpos[3 * 2 + 2], torso_zz = d->xmat[9 * 1 + 8];
    const double stand = tolerance_gaussian(head_z, 1.4, 1.4 / 4, 0.1) * tolerance_linear(torso_zz, 0.9, 1.9);
    r.reward = stand * (1 + 100 * along);
  }
  ++t_;
  if (t_ % resample_interval() == 0) draw_direction();  // after the reward, as the wrapper
  write_obs(obs);
  r.unstable = !stable;
  r.terminated = !stable || (ant && !(d->qpos[2] >= 0.2 && d->qpos[2] <= 1.0));
  r.truncated = !r.terminated && t_ >= max_episode_steps();
  return r;
}

std::vector<double> WalkerXYEnv::get_state() const {
  const auto* d = data_.get();
  const int nq = model_->nq, nv = model_->nv;
  std::vector<double> s(d->qpos, d->qpos + nq);
  s.insert(s.end(), d->qvel, d->qvel + nv);
  s.insert(s.end(), d->qacc_warmstart, d->qacc_warmstart + nv);  // the solver's warm start
  s.push_back(d->time);
  s.push_back(double(seed_));  // exact below 2^53: seeds of this code path are
  s.push_back(double(draws_));
  s.push_back(double(t_));
  s.push_back(z_[0]);
  s.push_back(z_[1]);
  return s;
}

void WalkerXYEnv::set_state(const std::vector<double>& s) {
  const long nq = model_->nq, nv = model_->nv;
  const size_t size = size_t(nq + 2 * nv + 6);
  if (s.size() != size)
    throw std::invalid_argument(name() + ": set_state: " + std::to_string(size) + " values expected, got " +
                                std::to_string(s.size()));
  auto* d = data_.get();
  std::copy(s.begin(), s.begin() + nq, d->qpos);
  std::copy(s.begin() + nq, s.begin() + nq + nv, d->qvel);
  size_t i = size_t(nq + 2 * nv);
  d->time = s[i++];
  seed_ = uint64_t(s[i++]);
  draws_ = int64_t(s[i++]);
  t_ = int64_t(s[i++]);
  z_[0] = s[i++], z_[1] = s[i++];
  mj_forward(model_.get(), d);
  std::copy(s.begin() + nq + nv, s.begin() + nq + 2 * nv, d->qacc_warmstart);
}

}  // namespace otql::locomotion
