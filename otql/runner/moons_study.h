// The tilted two-moons study (`otql toy moons`, OTQL paper Fig. 2): I-CFM, OT-CFM, EWFM and
// wCOT-CFM trained with the same network, batch and steps, evaluated on held-out conditions.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

#include "otql/core/config.h"
#include "otql/ot/coupling.h"
#include "otql/nn/flow.h"
#include "otql/core/runtime.h"

namespace otql {
class RunDir;
}

namespace otql::moons {

struct MoonsStudyConfig {
  RuntimeConfig runtime;
  FlowConfig flow;
  CouplingConfig coupling;  // λ, w_max, α, ε of EWFM and wCOT (kind is set per method)

  struct Train {
    int64_t steps = 5000;
    int64_t batch = 256;
    double lr = 1e-3;
    int64_t log_every = 250;
    template <class V>
    void visit(V& v) {
      v("steps", steps, at_least(1));
      v("batch", batch, at_least(2));
      v("lr", lr, positive());
      v("log_every", log_every, at_least(1));
    }
  } train;

  struct Problem {
    double source_radius = 3.0;
    double source_std = 0.3;
    double moon_scale = 1.5;
    double moon_noise = 0.05;
    std::vector<double> circles{1.2, 0.0, 0.8, -1.2, 0.0, 0.8};  // x, y, r triples
    std::string energy = "both";  // inside | outside | both
    template <class V>
    void visit(V& v) {
      v("source_radius", source_radius, positive());
      v("source_std", source_std, positive());
      v("moon_scale", moon_scale, positive());
      v("moon_noise", moon_noise, at_least(0));
      v("circles", circles);
      v("energy", energy, one_of({"inside", "outside", "both"}));
    }
  } moons;

  struct Eval {
    int64_t conditions = 8;
    int64_t samples = 2000;
    int64_t ref_samples = 100000;
    int64_t projections = 256;
    std::vector<int64_t> nfe{1, 2, 4, 100};
    template <class V>
    void visit(V& v) {
      v("conditions", conditions, at_least(1));
      v("samples", samples, at_least(10));
      v("ref_samples", ref_samples, at_least(100));
      v("projections", projections, at_least(1));
      v("nfe", nfe, at_least(1));
    }
  } eval;

  bool plot = true;
  std::string python = "/usr/bin/python3";

  MoonsStudyConfig() {
    flow.hidden = {128, 128, 128};
    coupling.lambda = 3.0;
    coupling.alpha = 4.0;
  }

  template <class V>
  void visit(V& v) {
    runtime.visit(v);
    v.section("flow", flow);
    v.section("coupling", coupling);
    v.section("train", train);
    v.section("moons", moons);
    v.section("eval", eval);
    v("plot", plot);
    v("python", python);
  }
};

// Overrides applied by --quick before the user's own (a ≤ 1 minute run).
std::vector<std::string> quick_overrides();

// Trains, evaluates, writes results.csv/json, samples.h5 and the PNGs into the run directory.
// The table is also printed. Networks, couplings and losses run on `dev`.
void run_study(const MoonsStudyConfig& cfg, const torch::Device& dev, RunDir& run_dir, const std::string& json_path);

}  // namespace otql::moons
