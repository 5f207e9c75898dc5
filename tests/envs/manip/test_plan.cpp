// The plan oracle (OGBench's 'play' recipe, envs/manip/plan/ and envs/manip/plan_expert.h): the
// noise filter against hand-computed numbers, keyframe interpolation, the follower's timing and
// action, play vs noisy data statistics on collected data, determinism, and the plan experts
// solving the tasks at zero noise.
#include <catch2/catch.hpp>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "envs/manip/collect.h"
#include "envs/manip/family.h"
#include "envs/manip/plan/keyframes.h"
#include "envs/manip/plan/lie.h"
#include "envs/manip/plan/plan_follower.h"
#include "envs/manip/plan/poses.h"
#include "envs/manip/plan/skill_plans.h"
#include "envs/manip/plan/smoothing.h"
#include "envs/manip/plan_expert.h"
#include "envs/manip/scene/scene_env.h"
#include "envs/registry.h"

using namespace otql;
using namespace otql::manip;
using namespace otql::manip::plan;

namespace {

constexpr double kPi = 3.14159265358979323846;

// Lag-k autocorrelation of x (mean removed).
double autocorr(const std::vector<double>& x, int lag) {
  double m = 0;
  for (double v : x) m += v;
  m /= double(x.size());
  double num = 0, den = 0;
  for (size_t i = 0; i < x.size(); ++i) {
    den += (x[i] - m) * (x[i] - m);
    if (i + size_t(lag) < x.size()) num += (x[i] - m) * (x[i + size_t(lag)] - m);
  }
  return num / den;
}

// The plan expert on the task from reset(seed), zero plan noise; true on success.
bool plan_episode(Env& env, Expert& expert, uint64_t seed, int* steps = nullptr) {
  std::vector<float> obs(size_t(env.observation_space().dim));
  env.reset(seed, obs.data());
  expert.set_seed(seed);
  expert.solve_task();
  for (int t = 0; t < env.max_episode_steps(); ++t) {
    double a[5];
    expert.act(a);
    const float f[5] = {float(a[0]), float(a[1]), float(a[2]), float(a[3]), float(a[4])};
    const auto r = env.step(f, obs.data());
    if (steps) *steps = t + 1;

    if (r.unstable) return false;
    if (r.terminated || r.truncated) {
      if (!r.success && std::getenv("OTQL_PLAN_DEBUG"))
        std::printf("  seed %llu failed: progress %.2f after %d steps\n", (unsigned long long)seed,
                    dynamic_cast<ManipEnv&>(env).progress_from_obs(obs.data()), t + 1);
      return r.success;
    }
  }
  return false;
}

const std::vector<std::string>& solve_tasks() {
  static const std::vector<std::string> t = [] {
    std::vector<std::string> out;
    for (const char* f : {"cube-single", "cube-double", "cube-triple", "scene", "puzzle-3x3"})
      for (int k = 1; k <= 5; ++k) out.push_back(std::string(f) + "-task" + std::to_string(k));
    return out;
  }();
  return t;
}

// Successes of the zero-noise plan expert over `episodes` resets per task (seeds 0..episodes−1).
int solved(const std::string& task, int episodes, double* mean_steps = nullptr) {
  auto env = make_task(task);
  auto expert = make_expert(dynamic_cast<ManipEnv&>(*env), Oracle::Plan, {0.0, 0.5});
  int ok = 0;
  long total = 0;
  for (int ep = 0; ep < episodes; ++ep) {
    int steps = 0;
    ok += plan_episode(*env, *expert, uint64_t(ep), &steps);
    total += steps;
  }
  if (mean_steps) *mean_steps = double(total) / episodes;
  return ok;
}

}  // namespace

TEST_CASE("the plan noise filter is scipy's gaussian_filter1d (sigma 0.5: radius 2, reflect)", "[plan]") {
  // By hand: weights exp(−k²/(2·0.25)) = 1, e^−2, e^−8 for |k| = 0, 1, 2, normalized.
  const double e2 = std::exp(-2.0), e8 = std::exp(-8.0), sum = 1 + 2 * e2 + 2 * e8;
  const double w0 = 1 / sum, w1 = e2 / sum, w2 = e8 / sum;
  CHECK(w0 == Approx(0.7866).epsilon(1e-4));
  CHECK(w1 == Approx(0.1064).epsilon(1e-3));
  CHECK(w2 == Approx(0.00026).epsilon(2e-2));
  const auto w = gaussian_kernel(0.5);
  REQUIRE(w.size() == 5);  // radius int(4·0.5 + 0.5) = 2
  CHECK(w[2] == Approx(w0).epsilon(1e-12));
  CHECK(w[1] == Approx(w1).epsilon(1e-12));
  CHECK(w[3] == Approx(w1).epsilon(1e-12));
  CHECK(w[0] == Approx(w2).epsilon(1e-12));
  CHECK(w[4] == Approx(w2).epsilon(1e-12));

  // An impulse at the left edge: reflection (x[−1] = x[0], x[−2] = x[1]) folds the kernel back.
  const auto y = gaussian_filter1d({1, 0, 0, 0, 0, 0}, 0.5);
  CHECK(y[0] == Approx(w0 + w1).epsilon(1e-12));
  CHECK(y[1] == Approx(w1 + w2).epsilon(1e-12));
  CHECK(y[2] == Approx(w2).epsilon(1e-12));
  CHECK(y[3] == 0.0);
  // A ramp at the right edge: x[5] = x[4] = 4, x[6] = x[3] = 3.
  const auto r = gaussian_filter1d({0, 1, 2, 3, 4}, 0.5);
  CHECK(r[4] == Approx(w0 * 4 + w1 * (3 + 4) + w2 * (2 + 3)).epsilon(1e-12));
  CHECK(r[2] == Approx(2.0).epsilon(1e-12));  // symmetric kernel: a ramp's inside is unchanged
  // scipy's documented examples (scipy.ndimage.gaussian_filter1d): σ 1, and σ 4, whose radius 16
  // exceeds the signal (repeated reflections).
  const auto s1 = gaussian_filter1d({1, 2, 3, 4, 5}, 1.0);
  const double ref1[5] = {1.42704095, 2.06782203, 3.0, 3.93217797, 4.57295905};
  for (int i = 0; i < 5; ++i) CHECK(s1[size_t(i)] == Approx(ref1[i]).epsilon(1e-8));
  const auto s4 = gaussian_filter1d({1, 2, 3, 4, 5}, 4.0);
  const double ref4[5] = {2.91948343, 2.95023502, 3.0, 3.04976498, 3.08051657};
  for (int i = 0; i < 5; ++i) CHECK(s4[size_t(i)] == Approx(ref4[i]).epsilon(1e-8));
  CHECK(reflect_index(-1, 5) == 0);
  CHECK(reflect_index(-2, 5) == 1);
  CHECK(reflect_index(5, 5) == 4);
  CHECK(reflect_index(6, 5) == 3);
  CHECK(reflect_index(-7, 3) == 0);  // a b c c b a | a b c: period 6, index −7 ≡ 5 is a
  CHECK(reflect_index(8, 3) == 2);   // 8 ≡ 2
}

TEST_CASE("the plan noise: scale per dimension and its smoothed autocorrelation", "[plan]") {
  const int n = 20000;
  std::vector<Sample> p(size_t(n), Sample{0.4, 0.1, 0.2, 0.5, 0.3});
  std::mt19937_64 rng(3);
  add_plan_noise(p, 0.1, 0.5, rng);
  const auto w = gaussian_kernel(0.5);
  double w2 = 0, lag1 = 0;
  for (size_t i = 0; i < w.size(); ++i) w2 += w[i] * w[i];
  for (size_t i = 0; i + 1 < w.size(); ++i) lag1 += w[i] * w[i + 1];
  const double base[5] = {0.4, 0.1, 0.2, 0.5, 0.3};
  for (int d = 0; d < 5; ++d) {
    std::vector<double> x;
    double ss = 0;
    for (const auto& s : p) x.push_back(s[size_t(d)] - base[d]), ss += x.back() * x.back();
    // Std: scale·0.1·‖w‖ (0.8009 of the white noise's); lag-1 autocorrelation Σ w_k w_k+1 / ‖w‖² = 0.261.
    CHECK(std::sqrt(ss / n) == Approx(kActionScale[d] * 0.1 * std::sqrt(w2)).epsilon(0.03));
    CHECK(autocorr(x, 1) == Approx(lag1 / w2).margin(0.03));
    CHECK(std::abs(autocorr(x, 3)) < 0.03);  // beyond the radius: uncorrelated
  }
  CHECK(lag1 / w2 == Approx(0.2612).epsilon(1e-3));
  // Level 0 draws nothing and changes nothing.
  std::vector<Sample> q(5, Sample{1, 2, 3, 4, 5});
  std::mt19937_64 r0(1), r1(1);
  add_plan_noise(q, 0.0, 0.5, r0);
  CHECK(q[2] == Sample{1, 2, 3, 4, 5});
  CHECK(r0() == r1());
}

TEST_CASE("keyframe plans: linear xyz and grasp, slerped yaw, OGBench's sampling loop", "[plan]") {
  std::vector<Keyframe> k = {{0.0, pose_from({0.3, 0.0, 0.2}, 0.5), 0.0},
                             {0.4, pose_from({0.5, -0.2, 0.1}, 1.5), 1.0},
                             {1.03, pose_from({0.5, -0.2, 0.3}, 3.0), 1.0},
                             {1.5, pose_from({0.4, 0.1, 0.3}, -3.0), 0.0}};
  const auto a = sample_at(k, 0.1);  // a quarter of the first segment
  CHECK(a[0] == Approx(0.35));
  CHECK(a[1] == Approx(-0.05));
  CHECK(a[2] == Approx(0.175));
  CHECK(a[3] == Approx(0.75));  // 0.5 + 0.25·(1.5 − 0.5)
  CHECK(a[4] == Approx(0.25));
  // Across ±π the slerp takes the short way: 3.0 → −3.0 is +0.283 rad, through π.
  const double t = 1.03 + 0.25 * (1.5 - 1.03);
  const auto b = sample_at(k, t);
  CHECK(b[3] == Approx(3.0 + 0.25 * (2 * kPi - 6.0)).epsilon(1e-9));
  CHECK(b[4] == Approx(0.75));
  const auto c = sample_at(k, 1.03 + 0.75 * (1.5 - 1.03));  // past π: wrapped to (−π, π]
  CHECK(c[3] == Approx(3.0 + 0.75 * (2 * kPi - 6.0) - 2 * kPi).epsilon(1e-9));
  // Samples every 0.05 s from 0 while t < 1.5 (t accumulated): 30, the first the start pose.
  const auto plan = sample_plan(k, kControlDt);
  int expect = 0;
  for (double s = 0.0; s < 1.5; s += 0.05) ++expect;
  CHECK(int(plan.size()) == expect);
  CHECK(plan.size() == 30);
  CHECK(plan[0][0] == Approx(0.3));
  CHECK(plan[8][4] == Approx(1.0));  // t = 0.4: the second keyframe
  CHECK(plan[8][3] == Approx(1.5));
  k[2].t = 0.3;
  CHECK_THROWS(sample_plan(k, kControlDt));
}

TEST_CASE("plan poses: SE(3) midpoint, shortest yaw, above", "[plan]") {
  // The screw midpoint of (0,0,0) yaw 0 and (1,1,0.2) yaw π/2: the planar part is a quarter turn
  // about (0, 1), so the midpoint is that turn's half: (sin 45°, 1 − cos 45°), not (0.5, 0.5).
  const Pose m = interpolate(pose_from({0, 0, 0}, 0), pose_from({1, 1, 0.2}, kPi / 2), 0.5);
  CHECK(m.pos[0] == Approx(std::sqrt(0.5)).epsilon(1e-9));
  CHECK(m.pos[1] == Approx(1 - std::sqrt(0.5)).epsilon(1e-9));
  CHECK(m.pos[2] == Approx(0.1).epsilon(1e-9));
  CHECK(yaw_of(m.rot) == Approx(kPi / 4).epsilon(1e-9));
  // Equal yaws: the plain mean.
  const Pose e = interpolate(pose_from({0.3, -0.1, 0.2}, 1.0), pose_from({0.5, 0.1, 0.4}, 1.0), 0.5);
  CHECK(e.pos[0] == Approx(0.4));
  CHECK(e.pos[1] == Approx(0.0).margin(1e-12));
  // shortest_yaw: the effector at 6.2 rad ([0, 2π)), a cube at 0.05: 0.05 + 2π is nearest.
  CHECK(yaw_of(shortest_yaw(6.2, 0.05, {0, 0, 0}, 4).rot) == Approx(0.05).epsilon(1e-9));
  CHECK(yaw_of(shortest_yaw(0.3, 1.0, {0, 0, 0}, 4).rot) == Approx(1.0).epsilon(1e-9));
  CHECK(yaw_of(shortest_yaw(0.3, 2.0, {0, 0, 0}, 4).rot) == Approx(2.0 - kPi / 2).epsilon(1e-9));
  CHECK(yaw_of(shortest_yaw(1.0, 3.1, {0, 0, 0}, 2).rot) == Approx(3.1 - kPi).epsilon(1e-9));
  CHECK(yaw_0_2pi(pose_from({0, 0, 0}, -0.5)) == Approx(2 * kPi - 0.5));
  CHECK(above(pose_from({0.1, 0.2, 0.3}, 0.7), 0.06).pos[2] == Approx(0.36));
}

TEST_CASE("the follower: index from sim time, hold at the end, normalized unwrapped action", "[plan]") {
  PlanFollower f;
  std::vector<Sample> p = {{0.40, 0.00, 0.20, 0.0, 0.0}, {0.41, 0.00, 0.20, 3.0, 0.5}, {0.50, 0.10, 0.20, 3.0, 1.0}};
  f.start(p, 2.0);
  const Effector e{{0.40, 0.0, 0.2}, -3.0, 0.25};
  double a[5];
  f.action(e, 2.0, a);
  CHECK(!f.done());
  CHECK(a[0] == Approx(0.0).margin(1e-12));
  CHECK(a[3] == Approx(1.0));  // (0 − (−3)) / 0.3 = 10, clipped
  // t a hair before the next sample (float sums of 25 × 0.002): 1e-7 puts it on sample 1.
  const double t1 = 2.0 + 0.05 - 1e-9;
  CHECK(f.index(t1) == 1);
  f.action(e, t1, a);
  CHECK(a[0] == Approx(0.2));            // 0.01 / 0.05
  CHECK(a[3] == Approx(1.0));            // 3 − (−3) = 6 rad: the long way, not wrapped to −0.28
  CHECK(a[4] == Approx(0.25));           // 0.5 − 0.25
  CHECK(!f.done());
  f.action(e, 2.1, a);                   // the last sample: used, and the plan is done
  CHECK(f.done());
  CHECK(a[0] == Approx(1.0));            // 0.1 / 0.05 = 2, clipped
  CHECK(a[1] == Approx(1.0));
  f.action(e, 5.0, a);                   // held
  CHECK(a[4] == Approx(0.75));
}

TEST_CASE("skill keyframes: OGBench's times, grasps and heights", "[plan]") {
  std::mt19937_64 rng(11);
  const Pose hand = pose_from({0.4, 0.2, 0.3}, 0.1), fin = pose_from({0.5, 0.0, 0.25}, -1.0);
  for (int rep = 0; rep < 50; ++rep) {
    const auto c = cube_keyframes({hand, pose_from({0.35, -0.1, 0.02}, 0.3), pose_from({0.5, 0.1, 0.02}, 2.0), fin}, rng);
    REQUIRE(c.size() == 11);
    const double nominal[11] = {0, 0.4, 1.0, 1.4, 1.8, 2.2, 2.6, 3.2, 3.6, 4.0, 4.4};
    const double grasp[11] = {0, 0, 0, 1, 1, 1, 1, 1, 0, 0, 0};
    for (int i = 0; i < 11; ++i) {
      CHECK(std::abs(c[size_t(i)].t - nominal[i]) <= 0.08 + 1e-12);
      CHECK(c[size_t(i)].grasp == grasp[i]);
    }
    CHECK(c[0].t == 0.0);
    CHECK(c[1].pose.pos[2] - 0.02 >= 0.1);  // pick 0.1 + U(0, 0.1) above the cube
    CHECK(c[1].pose.pos[2] - 0.02 <= 0.2);
    CHECK(c[2].pose.pos == std::array<double, 3>{0.35, -0.1, 0.02});
    CHECK(c[4].pose.pos == c[1].pose.pos);  // postpick = pick
    CHECK(c[5].pose.pos[2] >= 0.3 - 1e-12);  // clearance: the initial z + U(0, 0.2)
    CHECK(c[5].pose.pos[2] <= 0.5 + 1e-12);
    CHECK(std::fmod(yaw_0_2pi(c[2].pose) - 0.3 + 4 * kPi + 1e-9, kPi / 2) < 2e-9);  // a cube symmetry
    CHECK(c.back().pose.pos == fin.pos);

    const auto b = button_keyframes({hand, pose_from({0.58, 0.05, 0.048}, 0.58), fin, false}, rng);
    REQUIRE(b.size() == 5);
    const double d = std::hypot(0.4 - 0.58, 0.2 - 0.05, 0.3 - 0.108);
    const double bt[5] = {0, 0.4 * (0.5 + 4 * d), 0.4 * (0.5 + 4 * d) + 0.32, 0.4 * (0.5 + 4 * d) + 0.64,
                          0.4 * (0.5 + 4 * d) + 1.14};
    for (int i = 0; i < 5; ++i) CHECK(std::abs(b[size_t(i)].t - bt[i]) <= 0.04 + 1e-12);
    CHECK(b[1].pose.pos[2] == Approx(0.108));
    CHECK(b[2].pose.pos[2] == Approx(0.023));
    CHECK(b[0].grasp == 0.0);
    CHECK(b[2].grasp == 1.0);
    CHECK(b[4].grasp == 0.0);
    const auto pz = button_keyframes({hand, pose_from({0.425, 0.0, 0.048}, 0.425), fin, true}, rng);
    for (const auto& f : pz) CHECK(f.grasp == 1.0);  // the puzzle: closed throughout
    CHECK(yaw_of(pz[1].pose.rot) == Approx(0.425));

    const auto s = slide_keyframes({hand, pose_from({0.33, -0.2, 0.075}, 0.0), pose_from({0.33, -0.04, 0.075}, 0.0), fin,
                                    kDrawerApproach},
                                   rng);
    REQUIRE(s.size() == 8);
    const double st[8] = {0, 0.4, 0.6, 0.8, 1.0, 1.2, 1.4, 1.8};
    const double sg[8] = {0, 0, 0, 1, 1, 0, 0, 0};
    for (int i = 0; i < 8; ++i) {
      CHECK(std::abs(s[size_t(i)].t - st[i]) <= 0.04 + 1e-12);
      CHECK(s[size_t(i)].grasp == sg[i]);
    }
    CHECK(s[1].pose.pos[2] == Approx(0.195));
    CHECK(s[6].pose.pos[1] == Approx(-0.04));
    CHECK(std::abs(yaw_of(s[2].pose.rot)) < 1e-9);  // the hand at 0.1 rad: the handle's 0, not π
  }
}

TEST_CASE("play vs noisy data: the plan's noise is temporally correlated, the markov noise white", "[plan]") {
  // On collected data: r = the row's action − the action the recipe's expert gives in that state
  // without its noise (collect_*'s noiseless_actions), per dimension; its lag-1 autocorrelation
  // over consecutive rows of an episode. Only pairs where neither row is clipped in that
  // dimension (stored and noiseless action inside ±0.999) count: clipping turns any noise into a
  // state-dependent, persistent offset (a saturated expert action keeps only the noise that
  // points inward), which is not the noise process. There r is exactly the plan's smoothed
  // noise / scale (play), or ξ·N(0, σ) (noisy, rows without a random action).
  struct Lag {
    double rho;
    int pairs;
  };
  const auto lag1 = [](const TransitionData& d, const std::vector<float>& clean, int steps, int dim,
                       const std::vector<uint8_t>* random = nullptr) {
    const auto at = [&](int64_t i, const std::vector<float>& v) { return double(v[size_t(i * d.act_dim + dim)]); };
    const auto free = [&](int64_t i) {
      return std::abs(at(i, d.actions)) < 0.999 && std::abs(at(i, clean)) < 0.999 && !(random && (*random)[size_t(i)]);
    };
    // Each episode's residuals standardized on its own (the noisy recipe draws ξ per episode),
    // then the pairs of all episodes pooled.
    double sxy = 0, sxx = 0, syy = 0;
    int pairs = 0;
    for (int64_t e0 = 0; e0 < d.n; e0 += steps) {
      double m = 0, m2 = 0;
      int k = 0;
      for (int64_t i = e0; i < e0 + steps; ++i)
        if (free(i)) {
          const double r = at(i, d.actions) - at(i, clean);
          m += r, m2 += r * r, ++k;
        }
      if (k < 20) continue;
      m /= k;
      const double sd = std::sqrt(std::max(m2 / k - m * m, 1e-30));
      for (int64_t i = e0; i + 1 < e0 + steps; ++i)
        if (free(i) && free(i + 1)) {
          const double x = (at(i, d.actions) - at(i, clean) - m) / sd, y = (at(i + 1, d.actions) - at(i + 1, clean) - m) / sd;
          sxy += x * y, sxx += x * x, syy += y * y, ++pairs;
        }
    }
    return Lag{sxy / std::sqrt(sxx * syy), pairs};
  };
  for (const char* task : {"cube-double-task1", "scene-task1", "puzzle-3x3-task1"}) {
    CAPTURE(task);
    std::vector<float> clean_play, clean_noisy;
    std::vector<uint8_t> random_rows;
    PlayOptions po;
    po.episodes = 8, po.episode_steps = 500, po.seed = 5, po.noiseless_actions = &clean_play;
    const auto play = collect_play(task, po);
    NoisyOptions no;
    no.episodes = 8, no.episode_steps = 500, no.seed = 5, no.noiseless_actions = &clean_noisy;
    no.random_actions = &random_rows;
    const auto noisy = collect_noisy(task, no);
    REQUIRE(clean_play.size() == play.actions.size());
    REQUIRE(clean_noisy.size() == noisy.actions.size());
    for (int dim = 0; dim < 5; ++dim) {
      CAPTURE(dim);
      const Lag p = lag1(play, clean_play, po.episode_steps, dim);
      const Lag q = lag1(noisy, clean_noisy, no.episode_steps, dim, &random_rows);
      const Lag qr = lag1(noisy, clean_noisy, no.episode_steps, dim);
      if (q.pairs > 0)
        std::printf("%s dim %d: lag-1 autocorr. of (action - noiseless action): play %.3f (%d pairs), "
                    "noisy %.3f (%d pairs; %.3f with the random-action rows)\n",
                    task, dim, p.rho, p.pairs, q.rho, q.pairs, qr.rho);
      else
        std::printf("%s dim %d: lag-1 autocorr. of (action - noiseless action): play %.3f (%d pairs), noisy: no "
                    "unclipped pairs\n",
                    task, dim, p.rho, p.pairs);
      REQUIRE(p.pairs > 300);
      CHECK(p.rho > 0.15);  // the smoothed noise's 0.261
      // Noisy's gripper actions are always ±1 (no free pairs). A random action minus the expert's
      // carries the expert's (correlated) action, so those rows are left out here.
      if (q.pairs > 300) {
        CHECK(std::abs(q.rho) < 0.1);
        CHECK(p.rho - q.rho > 0.12);
      }
    }
  }
}

TEST_CASE("play data: layout, recipe attribute, OGBench sizes, determinism per seed", "[plan]") {
  PlayOptions defaults;
  CHECK(defaults.episodes == 1000);
  CHECK(defaults.episode_steps == 1000);
  CHECK(defaults.noise.level == 0.1);
  CHECK(defaults.noise.smoothing == 0.5);
  NoisyOptions nd;
  CHECK(nd.episodes == 1000);
  CHECK(nd.episode_steps == 1000);

  PlayOptions po;
  po.episodes = 2, po.episode_steps = 300, po.seed = 9;
  const auto d = collect_play("scene-task2", po);
  REQUIRE(d.n == 600);
  CHECK(d.generator.rfind("otql play: plan oracle", 0) == 0);
  CHECK(d.instruction.empty());
  CHECK(d.rewards.empty());
  CHECK(d.timeouts[299] == 1);
  CHECK(d.episode_ends[599] == 1);
  for (int64_t t = 0; t + 1 < d.n; ++t)
    if (!d.episode_ends[size_t(t)])
      for (int k = 0; k < d.obs_dim; ++k)
        REQUIRE(d.next_observations[size_t(t * d.obs_dim + k)] == d.observations[size_t((t + 1) * d.obs_dim + k)]);
  for (float a : d.actions) REQUIRE(std::abs(a) <= 1.f);
  CHECK(collect_play("scene-task2", po).actions == d.actions);
  po.seed = 10;
  CHECK(collect_play("scene-task2", po).actions != d.actions);
  NoisyOptions no;
  no.episodes = 1, no.episode_steps = 50;
  CHECK(collect_noisy("cube-single-task1", no).generator.rfind("otql noisy:", 0) == 0);
  // Only the OGBench families have plans.
  CHECK(has_plan_oracle("cube-single-task1"));
  CHECK(has_plan_oracle("puzzle-3x3-task2"));
  CHECK(!has_plan_oracle("arrange-boxes"));
  CHECK(!has_plan_oracle("open-microwave"));
  CHECK(!has_plan_oracle("pointmaze-medium-task1"));
  CHECK_THROWS_WITH(collect_play("arrange-boxes", po), Catch::Contains("no plan oracle"));

  // solve_task: the same seed gives the same actions, another seed other ones.
  auto env = make_task("cube-double-task4");
  auto expert = make_expert(dynamic_cast<ManipEnv&>(*env), Oracle::Plan, {0.1, 0.5});
  const auto run = [&](uint64_t seed) {
    std::vector<float> obs(size_t(env->observation_space().dim)), acts;
    env->reset(3, obs.data());
    expert->set_seed(seed);
    expert->solve_task();
    for (int t = 0; t < 60; ++t) {
      double a[5];
      expert->act(a);
      const float f[5] = {float(a[0]), float(a[1]), float(a[2]), float(a[3]), float(a[4])};
      acts.insert(acts.end(), f, f + 5);
      env->step(f, obs.data());
    }
    return acts;
  };
  const auto a1 = run(1);
  CHECK(run(1) == a1);
  CHECK(run(2) != a1);
}

TEST_CASE("the scene's health check of play episodes (OGBench generate_manipspace.py:157-167)", "[plan]") {
  auto env = make_task("scene-task1");
  auto& scene = dynamic_cast<SceneEnv&>(*env);
  std::vector<float> obs(size_t(env->observation_space().dim));
  env->reset(0, obs.data());
  auto expert = make_expert(scene, Oracle::Plan);
  const auto at = [&](double x, double y, double z) {
    const double p[3] = {x, y, z};
    scene.set_cube(p, 0.0);
    return expert->healthy();
  };
  CHECK(at(0.4, 0.0, 0.02));
  CHECK(!at(0.4, 0.29, 0.02));    // too far toward the window
  CHECK(!at(0.33, -0.31, 0.02));  // too far toward the drawer, not in it
  CHECK(at(0.33, -0.356, 0.066));  // in the drawer
  CHECK(!at(0.33, -0.356, 0.09));
  CHECK(make_expert(dynamic_cast<ManipEnv&>(*make_task("cube-single-task1")), Oracle::Plan)->healthy());
}

TEST_CASE("plan demos: successful episodes from the plan oracle", "[plan]") {
  DemoOptions dm;
  dm.episodes = 2, dm.seed = 4, dm.oracle = Oracle::Plan, dm.noise = 0.1;
  const auto d = collect_demos("puzzle-3x3-task1", dm);
  int ends = 0;
  for (int64_t t = 0; t < d.n; ++t) ends += d.terminals[size_t(t)];
  CHECK(ends == 2);
  CHECK(d.generator.rfind("otql demos: plan oracle", 0) == 0);
}

TEST_CASE("the plan experts solve the tasks at zero noise (5 episodes per task)", "[plan]") {
  int total = 0, n = 0;
  for (const auto& task : solve_tasks()) {
    CAPTURE(task);
    const int ok = solved(task, 5);
    CHECK(ok >= 4);
    total += ok, n += 5;
  }
  CHECK(total >= 0.95 * n);
}

// 100 episodes per task (seeds 0..99): `otql_tests "[plan-success]"` prints the rates
// (OTQL_PLAN_TASK=<substring> picks tasks; OTQL_PLAN_DEBUG=1 prints each failed episode).
TEST_CASE("plan expert success rates, 100 episodes per task", "[.slow][plan-success]") {
  const char* only = std::getenv("OTQL_PLAN_TASK");
  for (const auto& task : solve_tasks()) {
    if (only && task.find(only) == std::string::npos) continue;
    double steps = 0;
    const int ok = solved(task, 100, &steps);
    std::printf("%-18s %3d/100  mean episode %.1f steps\n", task.c_str(), ok, steps);
    std::fflush(stdout);
    CHECK(ok >= 95);
  }
}
