// The task interface shared by every environment (torch-free). Observations and actions are
// float vectors written into caller-owned buffers, so stepping allocates nothing.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

struct mjModel_;
struct mjData_;

namespace otql {

struct BoxSpace {
  int dim = 0;
  std::vector<float> low, high;
};

struct StepResult {
  double reward = 0;
  bool terminated = false;  // success or an unrecoverable state
  bool truncated = false;   // time limit
  bool success = false;
  bool unstable = false;    // the simulator reported bad accelerations (mjWARN_BADQACC)
};

class Env {
 public:
  virtual ~Env() = default;
  virtual std::string name() const = 0;
  virtual const BoxSpace& observation_space() const = 0;
  virtual const BoxSpace& action_space() const = 0;
  virtual int max_episode_steps() const = 0;
  // Actions per second of simulated time (a robot's control rate); 0 where the task has no clock.
  virtual double control_hz() const { return 0; }
  // Starts an episode; the same seed gives the same start.
  virtual void reset(uint64_t seed, float* obs) = 0;
  // Applies one action (clipped to the action space) and writes the next observation.
  virtual StepResult step(const float* action, float* obs) = 0;
  // The task's success test on a stored observation (single-task relabelling of datasets).
  virtual bool success_from_obs(const float* obs) const = 0;
  // The simulator and episode state, so that a resumed run continues an episode exactly.
  virtual std::vector<double> get_state() const = 0;
  virtual void set_state(const std::vector<double>& state) = 0;
  // The single-task reward of a stored observation ("pre" timing; dataset relabelling). The
  // default is OGBench's binary form, success − 1; multi-subtask tasks count subtasks.
  virtual double reward_from_obs(const float* obs) const { return success_from_obs(obs) ? 0.0 : -1.0; }
  // How much of the task a stored observation has done, in [0, 1] (a diagnostic next to the
  // success rate: it moves before success does). Default: 1 on success, else 0; the
  // manipulation tasks give the share of their subtasks (cubes at their goals, buttons right,
  // boxes on their pads).
  virtual double progress_from_obs(const float* obs) const { return success_from_obs(obs) ? 1.0 : 0.0; }
  // The simulator behind a MuJoCo task (for rendering); null for tasks without one.
  virtual const mjModel_* mj_model() const { return nullptr; }
  virtual const mjData_* mj_data() const { return nullptr; }
  // Pixel observations (tasks with cameras; obs_mode: pixels): after enable_pixels every reset,
  // step and set_state renders each listed camera at size×size RGB; write_image copies the
  // current frames, camera after camera, as image_bytes() uint8 values. Tasks without cameras
  // refuse with std::invalid_argument.
  virtual void enable_pixels(int size, const std::vector<std::string>& cameras, int samples = 0);
  virtual int64_t image_bytes() const { return 0; }
  virtual void write_image(uint8_t* /*out*/) const {}
};

// Which frames a pixel run renders (obs_mode: pixels): size 0 = state observations only.
struct PixelSpec {
  int size = 0;
  std::vector<std::string> cameras{"front"};
  bool enabled() const { return size > 0; }
};

// An action chunk a_{t:t+H} executed open loop; stops early when the episode ends.
struct ChunkResult {
  double discounted_reward = 0;  // Σ_{i<steps} γ^i r_{t+i}
  int steps = 0;
  bool terminated = false, truncated = false, success = false, unstable = false;
};

// The transitions of executed steps, for the replay buffer (actions as applied: clipped).
struct Trace {
  std::vector<float> obs, act, next_obs, reward;
  std::vector<uint8_t> terminal, end;  // terminal: success/unrecoverable; end: last step of an episode
  std::vector<uint8_t> images, next_images;  // the frames of obs / next_obs (pixel envs only)
  int64_t size() const { return int64_t(reward.size()); }
  void clear();
  void append(const Trace& other);
};

// `obs` holds s_t on entry and the last observation on return; `trace` (optional) gets
// every executed step.
ChunkResult run_chunk(Env& env, const float* actions, int horizon, double gamma, float* obs, Trace* trace = nullptr);

}  // namespace otql
