#include "envs/moons/moons.h"

#include <cmath>

namespace otql::moons {

torch::Tensor MoonsProblem::sample_source(int64_t n) const {
  auto k = torch::randint(8, {n}, torch::kLong).to(torch::kFloat);
  auto ang = k * (2 * M_PI / 8);
  auto centers = torch::stack({torch::cos(ang), torch::sin(ang)}, 1) * source_radius;
  return centers + source_std * torch::randn({n, 2});
}

torch::Tensor MoonsProblem::sample_target(const torch::Tensor& theta) const {
  const int64_t n = theta.size(0);
  auto upper = torch::rand({n}) < 0.5;
  auto t = torch::rand({n}) * M_PI;
  // Upper moon (cos t, sin t); lower moon (1 − cos t, 0.5 − sin t); centred on the origin.
  auto x = torch::where(upper, torch::cos(t), 1 - torch::cos(t)) - 0.5;
  auto y = torch::where(upper, torch::sin(t), 0.5 - torch::sin(t)) - 0.25;
  auto p = torch::stack({x, y}, 1) * moon_scale + moon_noise * torch::randn({n, 2});
  auto c = torch::cos(theta).unsqueeze(1), s = torch::sin(theta).unsqueeze(1);
  auto px = p.select(1, 0).unsqueeze(1), py = p.select(1, 1).unsqueeze(1);
  return torch::cat({c * px - s * py, s * px + c * py}, 1);
}

torch::Tensor MoonsProblem::condition(const torch::Tensor& theta) {
  return torch::stack({torch::cos(theta), torch::sin(theta)}, 1);
}

torch::Tensor MoonsProblem::energy(const torch::Tensor& x) const {
  auto inside = torch::zeros({x.size(0)}, torch::kBool);
  for (const auto& c : circles) {
    auto d2 = (x.select(1, 0) - c.x).pow(2) + (x.select(1, 1) - c.y).pow(2);
    inside = inside | (d2 <= c.r * c.r);
  }
  return (energy_inside ? inside : ~inside).to(torch::kFloat);
}

double sliced_wasserstein(const torch::Tensor& x, const torch::Tensor& y, int64_t projections) {
  TORCH_CHECK(x.sizes() == y.sizes(), "sliced_wasserstein: equal-size sets expected");
  auto dirs = torch::randn({x.size(1), projections});
  dirs = dirs / dirs.norm(2, 0, true);
  auto px = std::get<0>(torch::sort(torch::mm(x, dirs), 0));
  auto py = std::get<0>(torch::sort(torch::mm(y, dirs), 0));
  return std::sqrt((px - py).pow(2).mean().item<double>());
}

}  // namespace otql::moons
