// The configs of `otql bench update | act | env | sinkhorn` (in a header so that `otql config
// show` and the tests can describe them).
#pragma once

#include <string>
#include <vector>

#include "agents/agent.h"
#include "agents/vla.h"
#include "envs/registry.h"
#include "otql/core/config.h"
#include "otql/core/runtime.h"
#include "otql/cli/bench_peer.h"

namespace otql::cli {

struct UpdateBenchConfig {
  RuntimeConfig runtime;
  AgentSection agent;
  int64_t obs_dim = 2, act_dim = 2, horizon = 5, batch = 256;
  int64_t warmup = 5, steps = 30;
  std::vector<int64_t> thread_counts{1, 2};
  int64_t gemm_width = 256;  // k = n of the reference GEMM (the hidden width)
  PeerConfig peers;          // PyTorch eager of the same update (scripts/peers/torch_update.py)
  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v.section("agent", agent);
    v.section("peers", peers);
    v("obs_dim", obs_dim, at_least(1));
    v("act_dim", act_dim, at_least(1));
    v("horizon", horizon, at_least(1));
    v("batch", batch, at_least(2));
    v("warmup", warmup, at_least(0));
    v("steps", steps, at_least(1));
    v("thread_counts", thread_counts, at_least(1));
    v("gemm_width", gemm_width, at_least(1));
  }
};

struct ActBenchConfig {
  RuntimeConfig runtime;
  AgentSection agent;  // otql: flow.nfe and num_samples are swept
  int64_t obs_dim = 2, act_dim = 2, horizon = 5;
  std::vector<int64_t> nfes{1, 2, 3, 5, 10};
  std::vector<int64_t> samples{1, 5, 32};
  std::vector<int64_t> batches{1, 50};
  std::vector<int64_t> thread_counts;  // each setting at each count; empty: `threads` alone
  // Timed calls per setting: at least min_repeats and seconds_per_setting, at most max_repeats
  // (1000 calls make the p99 the 10th-slowest call, not a single outlier).
  double seconds_per_setting = 0.5;
  int64_t min_repeats = 1000, max_repeats = 1000000;
  PeerConfig peers;  // PyTorch eager and frozen TorchScript of the same sampler (scripts/peers/torch_act.py)
  // vla.backbone set: the agent behind that frozen backbone (agents/vla.h), timed on random
  // frames of vla_image_size and obs_dim states (the backbone once per call, then the head).
  VLAConfig vla;
  int64_t vla_image_size = 32, vla_cameras = 1;
  bool vla_fused_backbone = true;  // false: the backbone on LibTorch's path (otql/nn/vla_fast.h is the fused one)
  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v.section("agent", agent);
    v("obs_dim", obs_dim, at_least(1));
    v("act_dim", act_dim, at_least(1));
    v("horizon", horizon, at_least(1));
    v.section("vla", vla);
    v("vla_image_size", vla_image_size, at_least(1));
    v("vla_cameras", vla_cameras, at_least(1));
    v("vla_fused_backbone", vla_fused_backbone);
    v("nfes", nfes, at_least(1));
    v("samples", samples, at_least(1));
    v("batches", batches, at_least(1));
    v("thread_counts", thread_counts, at_least(1));
    v("seconds_per_setting", seconds_per_setting, positive());
    v("min_repeats", min_repeats, at_least(1));
    v("max_repeats", max_repeats, at_least(1));
    v.section("peers", peers);
  }
};

struct EnvBenchConfig {
  RuntimeConfig runtime;
  std::string task = "pointmaze-medium-task1";
  ObservationConfig observation;  // obs_mode=pixels: every env renders its cameras after each step
  AgentSection agent;  // the policy for "with inference"
  int64_t horizon = 5;
  int64_t num_envs = 50;
  int64_t chunks = 200;          // chunks per vectorized measurement
  int64_t single_steps = 20000;  // steps of the single-env measurement
  std::vector<int64_t> thread_counts{1, 2};
  // The point maze's exact contact-free shortcut (envs/pointmaze/pointmaze_env.h: no mj_step
  // while the point is clear of every wall); false times raw MuJoCo stepping. Other tasks have
  // no such shortcut and ignore it.
  bool contact_free_shortcut = true;
  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v("task", task);
    v("contact_free_shortcut", contact_free_shortcut);
    observation.visit(v);
    v.section("agent", agent);
    v("horizon", horizon, at_least(1));
    v("num_envs", num_envs, at_least(1));
    v("chunks", chunks, at_least(1));
    v("single_steps", single_steps, at_least(1));
    v("thread_counts", thread_counts, at_least(1));
  }
};

struct SinkhornBenchConfig {
  RuntimeConfig runtime;
  std::vector<int64_t> sizes{64, 256, 1024};
  std::vector<int64_t> dims{4, 32};
  std::vector<double> eps{0.05, 0.01};
  std::vector<int64_t> batches{1, 8};
  std::string eps_mode = "mean";
  double tol = 1e-4;
  int64_t max_iter = 5000;
  int64_t check_every = 10;
  int64_t check_phase = 1;  // otql checks at iterations 1, 11, 21, … as POT does (0: 10, 20, …)
  int64_t repeats = 7;
  std::vector<int64_t> thread_counts{1, 0};  // 0 = all usable cores
  bool pot = true;
  std::string python = "/usr/bin/python3";  // Debian's python3 has python3-pot and python3-h5py

  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v("sizes", sizes, at_least(2));
    v("dims", dims, at_least(1));
    v("eps", eps, positive());
    v("batches", batches, at_least(1));
    v("eps_mode", eps_mode, one_of({"absolute", "mean", "max"}));
    v("tol", tol, positive());
    v("max_iter", max_iter, at_least(1));
    v("check_every", check_every, at_least(1));
    v("check_phase", check_phase, at_least(0));
    v("repeats", repeats, at_least(1));
    v("thread_counts", thread_counts, at_least(0));
    v("pot", pot);
    v("python", python);
  }
};

}  // namespace otql::cli
