// `otql pretrain` (issue 16, the "community data" stage of SmolVLA): the vision-language
// backbone (otql/nn/vla_backbone.h) and an action head trained together with conditional flow
// matching on several pixel datasets of the manipulation suite (demos and play data of
// several tasks, each with its instruction; play data have none: all PAD), DrQ random shifts
// on the frames. Writes the backbone file the later stages load frozen (vla.backbone).
//   each step: batch/K chunks from each of the K datasets (its states normalized by its own
//   statistics and zero-padded to encoder.state_dim, its actions zero-padded to act_dim),
//   prefix = encoder(shift(frames), words, state) + the raw-state token (as agents/vla.h),
//   L = mean over valid steps ‖v(t, x_t | prefix) − (a − z)‖², x_t = t a + (1 − t) z.
#pragma once

#include <string>
#include <vector>

#include "envs/registry.h"
#include "otql/core/config.h"
#include "otql/core/json.h"
#include "otql/core/runtime.h"
#include "otql/nn/action_head.h"
#include "otql/nn/vla_backbone.h"

namespace otql {

class RunDir;

struct PretrainConfig {
  RuntimeConfig runtime;
  std::vector<std::string> datasets;  // pixel datasets (otql collect ... obs_mode=pixels)
  ObservationConfig observation;      // image_size and cameras of the datasets
  VLAEncoderConfig encoder;           // image_size/cameras come from the observation keys
  ActionHeadConfig head;              // the pretraining head (token_dim: the encoder's d_model)
  int64_t horizon = 10;               // action chunk
  int64_t act_dim = 5;                // actions zero-padded to this size (4-D and 5-D tasks together)
  int64_t steps = 2000;
  int64_t batch = 64;
  double lr = 3e-4;
  int64_t augment_pad = 4;            // DrQ shift in pixels (0: off)
  int64_t log_every = 100;
  std::string output = "backbones/vla-backbone.pt";

  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v("datasets", datasets, file_path());
    observation.visit(v);
    v("patch", encoder.patch, at_least(1));
    v("d_model", encoder.d_model, at_least(8));
    v("heads", encoder.heads, at_least(1));
    v("layers", encoder.layers, at_least(1));
    v("max_words", encoder.max_words, at_least(1));
    v("state_dim", encoder.state_dim, at_least(1));
    v.section("head", head);
    v("horizon", horizon, at_least(1));
    v("act_dim", act_dim, at_least(1));
    v("steps", steps, at_least(1));
    v("batch", batch, at_least(2));
    v("lr", lr, positive());
    v("augment_pad", augment_pad, at_least(0));
    v("log_every", log_every, at_least(1));
    v("output", output, file_path());
  }
};

// Checks the config and every dataset's header (frames, sizes) before a run directory
// exists; throws ConfigError / H5Error naming `file`, the dataset and the key.
void validate_pretrain_config(const PretrainConfig& cfg, const std::string& file);

// Trains and writes cfg.output; returns the summary it wrote (loss, wall time, speed).
Json run_pretrain(const PretrainConfig& cfg, const torch::Device& device, RunDir& run_dir);

}  // namespace otql
