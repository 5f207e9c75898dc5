// The config of `otql collect` (its own header so that `otql config show` and the tests can
// describe it).
#pragma once

#include <string>

#include "envs/registry.h"
#include "otql/core/config.h"
#include "otql/core/runtime.h"

namespace otql::cli {

struct CollectConfig {
  RuntimeConfig runtime;
  std::string task = "pointmaze-medium-task1";
  int64_t episodes = 1000;
  int64_t episode_steps = 1000;
  // > 0: collect in chunks of this many episodes, each from its own seed and saved under
  // <path>.parts/ when done, so that a killed collection continues where it stopped (rerun the
  // same command with --overwrite); the data then differ from one unchunked stream. 0: one stream.
  int64_t chunk_episodes = 0;
  // navigate (point mazes); play, noisy or demos (manipulation); "" = navigate / play (noisy for
  // the families without a plan oracle: arrange-boxes, open-microwave)
  std::string mode;
  double noise = 0.5;             // navigate: Gaussian action noise σ (OGBench: 0.5 point, 0.2 ant)
  double plan_noise = 0.1;        // play: the plan's noise level (OGBench --noise)
  double noise_smoothing = 0.5;   // play: its Gaussian smoothing σ in steps (OGBench --noise_smoothing)
  double max_noise = 0.1;         // noisy: ξ ~ U(0, max_noise) per episode
  double random_action_prob = -1; // noisy: < 0 = the family's default (0.1 cubes, 0.2 puzzle)
  double demo_noise = 0.02;       // demos: ξ of the action noise (markov) / the plan's noise level (plan)
  std::string demo_oracle = "markov";  // demos: markov (closed-loop expert) or plan
  ObservationConfig observation;  // manipulation: state, or pixels (frames stored next to the states)
  std::string expert;  // navigate on antmaze: the run directory of the walking expert (sac on ant-xy)
  std::string path;  // default: datasets/<task>-<mode>-seed<seed>.h5
  MazeConfig maze;   // optional custom grid

  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v("task", task);
    v.section("maze", maze);
    v("episodes", episodes, at_least(1));
    v("episode_steps", episode_steps, at_least(2));
    v("chunk_episodes", chunk_episodes, at_least(0));
    v("mode", mode, one_of({"", "navigate", "play", "noisy", "demos"}));
    v("noise", noise, at_least(0));
    v("plan_noise", plan_noise, in_range(0, 1));
    v("noise_smoothing", noise_smoothing, in_range(0, 10));
    v("max_noise", max_noise, in_range(0, 1));
    v("random_action_prob", random_action_prob, in_range(-1, 1));
    v("demo_noise", demo_noise, in_range(0, 1));
    v("demo_oracle", demo_oracle, one_of({"markov", "plan"}));
    observation.visit(v);
    v("expert", expert, file_path());
    v("path", path, file_path());
  }
};

}  // namespace otql::cli
