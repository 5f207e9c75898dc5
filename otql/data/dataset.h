// Offline datasets on disk: HDF5 in a D4RL-like layout, readable by h5py; every key, dtype and
// convention is in docs/datasets.md. Format 2 (attribute version "otql-dataset-2", written now):
//   observations [N,do], actions [N,da], next_observations [N,do], qpos [N,nq], qvel [N,nv]
//   (float32), episode_ends [N] and timeouts [N] (HDF5 booleans); rewards [N] (float32) and
//   terminals [N] (bool) only in single-task files (demos); attributes task, generator, seed,
//   version, ... (strings: fixed-length UTF-8). Format 1 ("otql-dataset-1", files already on
//   disk): rewards, terminals and timeouts always present (uint8 flags, zero placeholders in
//   navigate/play data), no episode_ends; still read, the same data after relabelling.
// Loading validates every key and rejects, naming the file and the key: a missing key,
// mismatched lengths or shapes, NaN/Inf values, an empty file, a file that is not HDF5.
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <utility>
#include <vector>

namespace otql {

struct TransitionData {
  int64_t n = 0, obs_dim = 0, act_dim = 0, nq = 0, nv = 0;
  std::vector<float> observations, actions, rewards, next_observations, qpos, qvel;
  // episode_ends[t]: row t is the last transition of its episode (whatever ended it);
  // timeouts[t]: the episode was cut there by the time limit. rewards/terminals are the
  // single-task values (terminals[t]: observations[t] is a success): empty for task-agnostic
  // data (navigate, play) until relabel_single_task fills them.
  std::vector<uint8_t> terminals, timeouts, episode_ends;
  std::string task, generator;
  int64_t seed = 0;
  // Pixel observations (optional; datasets images/<camera> and next_images/<camera>, uint8
  // [N, S, S, 3], chunked, compressed, checksummed): the frames of observations[t] and of
  // next_observations[t] per camera. Loaded as uint8, never converted to float here.
  int64_t image_size = 0;
  std::vector<std::string> cameras;
  std::vector<std::vector<uint8_t>> images, next_images;  // per camera, N·S·S·3
  std::string instruction;                                // the task's language instruction
  // Extra string attributes written as they are (otql serve's episodes: policy_version, demo,
  // client); not read back by read_dataset (H5Reader::attr_string reads them).
  std::vector<std::pair<std::string, std::string>> attributes;
};

// Appends `more`'s rows to `into` (into empty: a copy); throws std::invalid_argument when the
// dimensions, cameras or the presence of rewards differ.
void append_data(TransitionData& into, const TransitionData& more);

// Format 2; rewards and terminals are written only when `d` has them (both or neither).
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
// manipulation families), terminals[t] its success test. Sizes rewards/terminals to n (a file
// without them reads them empty).
void relabel_single_task(TransitionData& d, const std::function<double(const float*)>& reward,
                         const std::function<bool(const float*)>& success);

}  // namespace otql
