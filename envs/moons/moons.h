// The conditional two-moons problem of the OTQL paper's Fig. 2.
//   source  z ~ mixture of 8 Gaussians on a circle
//   target  a ~ two moons rotated by a continuous condition θ; c = (cos θ, sin θ)
//   energy  E(a) = 1 inside given circles and 0 elsewhere ("inside"), or the inverse ("outside")
// The tilted target is π̃(a|c) ∝ π(a|c) e^{−λ E(a)}.
#pragma once

#include <torch/torch.h>

#include <string>
#include <vector>

namespace otql::moons {

struct Circle {
  double x, y, r;
};

struct MoonsProblem {
  double source_radius = 3.0;
  double source_std = 0.3;
  double moon_noise = 0.05;
  double moon_scale = 1.5;
  std::vector<Circle> circles;
  bool energy_inside = true;  // E = 1 inside the circles (else outside)

  torch::Tensor sample_source(int64_t n) const;                  // [n,2]
  torch::Tensor sample_target(const torch::Tensor& theta) const;  // [n,2], one sample per θ
  static torch::Tensor condition(const torch::Tensor& theta);    // [n,2]
  torch::Tensor energy(const torch::Tensor& x) const;             // [n] in {0,1}
};

// Sliced Wasserstein-2 distance between two equal-size point sets, over `projections` random
// directions (drawn from torch's generator).
double sliced_wasserstein(const torch::Tensor& x, const torch::Tensor& y, int64_t projections);

}  // namespace otql::moons
