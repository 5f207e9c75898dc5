// The task registry (mujoco_mpc style): plain functions returning the available tasks.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "envs/env.h"
#include "otql/core/config.h"

namespace otql {

// A custom point-maze grid from YAML (the `maze:` section of train and collect configs):
//   maze: {name: corridor, rows: ["11111", "10001", "11111"], tasks: [1, 1, 1, 3]}
// `tasks` lists (start row, start col, goal row, goal col) quadruples; task k becomes
// pointmaze-<name>-task<k>. Registered once per process; the reference names are reserved.
struct MazeConfig {
  std::string name;
  std::vector<std::string> rows;
  std::vector<int64_t> tasks;
  template <class V>
  void visit(V& v) {
    v("name", name);
    v("rows", rows);
    v("tasks", tasks);
  }
};
// Registers `cfg` when it names a maze (no-op for an empty section); throws ConfigError naming
// `where` (the config file) and the key for a bad grid or task.
void register_custom_maze(const MazeConfig& cfg, const std::string& where);

// The observation keys of train and collect configs (top level):
//   obs_mode: state | pixels, image_size: 64, cameras: [front]   (cameras: front, wrist)
// pixels renders the listed cameras offscreen next to the state (manipulation tasks only).
struct ObservationConfig {
  std::string obs_mode = "state";
  int64_t image_size = 64;
  std::vector<std::string> cameras = {"front"};
  template <class V>
  void visit(V& v) {
    v("obs_mode", obs_mode, one_of({"state", "pixels"}));
    v("image_size", image_size, in_range(8, 512));
    v("cameras", cameras);
  }
  bool pixels() const { return obs_mode == "pixels"; }
  PixelSpec spec() const { return pixels() ? PixelSpec{int(image_size), cameras} : PixelSpec{}; }
  int64_t image_bytes() const { return pixels() ? int64_t(cameras.size()) * image_size * image_size * 3 : 0; }
};
// Throws ConfigError naming `file` and the key when pixels do not apply to `task` (a task
// without cameras, no or an unknown camera).
void validate_observation(const ObservationConfig& cfg, const std::string& task, const std::string& file);

struct TaskInfo {
  std::string name;         // e.g. pointmaze-medium-task1
  std::string description;
};

std::vector<TaskInfo> registered_tasks();

// Creates a task by name; throws std::invalid_argument listing the known names otherwise.
// Tasks of one family share one compiled mjModel (each Env owns its mjData).
std::unique_ptr<Env> make_task(const std::string& name);

}  // namespace otql
