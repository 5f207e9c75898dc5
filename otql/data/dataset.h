// Offline datasets on disk: HDF5 in a D4RL-like layout, readable by h5py.
//   observations [N,do], actions [N,da], rewards [N], terminals [N], timeouts [N],
//   next_observations [N,do], qpos [N,nq], qvel [N,nv]; attributes task, seed, generator, version.
// Loading validates every key and rejects, naming the file and the key: a missing key,
// mismatched lengths or shapes, NaN/Inf values, an empty file, a file that is not HDF5.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace otql {

struct TransitionData {
  int64_t n = 0, obs_dim = 0, act_dim = 0, nq = 0, nv = 0;
  std::vector<float> observations, actions, rewards, next_observations, qpos, qvel;
  std::vector<uint8_t> terminals, timeouts;
  std::string task, generator;
  int64_t seed = 0;
  // Pixel observations (optional; datasets images/<camera> and next_images/<camera>, uint8
  // [N, S, S, 3], chunked, compressed, checksummed): the frames of observations[t] and of
  // next_observations[t] per camera. Loaded as uint8, never converted to float here.
  int64_t image_size = 0;
  std::vector<std::string> cameras;
  std::vector<std::vector<uint8_t>> images, next_images;  // per camera, N·S·S·3
  std::string instruction;                                // the task's language instruction
};

void write_dataset(const std::string& path, const TransitionData& d);

// The memory a dataset (or a replay buffer) may take: half of this machine's RAM, checked
// against declared sizes before anything is allocated.
int64_t memory_budget();

// Reads and validates; `expect_obs_dim`/`expect_act_dim` (if > 0) must match the task's.
// `with_images` false skips the frames of a pixel dataset (state-only training).
TransitionData read_dataset(const std::string& path, int64_t expect_obs_dim = 0, int64_t expect_act_dim = 0,
                            bool with_images = false);

// The checks of read_dataset that need no data (keys, shapes, types, declared sizes, attributes,
// frame shapes): `n`, the widths, cameras and attributes filled, no values read. For
// validating a config before a run directory exists.
TransitionData probe_dataset(const std::string& path, int64_t expect_obs_dim = 0, int64_t expect_act_dim = 0,
                             bool with_images = false);

// Single-task relabelling from stored states ("pre" timing, as OGBench): rewards[t] is the
// task's reward of observations[t] (success − 1 for binary tasks, #solved − #subtasks for the
// manipulation families), terminals[t] its success test.
void relabel_single_task(TransitionData& d, const std::function<double(const float*)>& reward,
                         const std::function<bool(const float*)>& success);

}  // namespace otql
