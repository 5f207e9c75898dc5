// Offscreen rendering (OSMesa): deterministic frames that follow the state, size and camera
// errors, atomic PNG files, and a point-maze frame.
#include <catch2/catch.hpp>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <vector>

#include "envs/mujoco_model.h"
#include "envs/registry.h"
#include "envs/render/offscreen.h"
#include "envs/render/png.h"

using namespace otql;

namespace {

const char* kScene = R"(<mujoco model="render-test">
  <visual><global offwidth="128" offheight="128"/></visual>
  <worldbody>
    <light pos="0 0 3" dir="0 0 -1"/>
    <geom name="floor" type="plane" size="2 2 0.1" rgba="0.8 0.8 0.8 1"/>
    <camera name="front" pos="0 -2 0.6" xyaxes="1 0 0 0 0 1"/>
    <body name="box" pos="0 0 0.2">
      <freejoint/>
      <geom type="box" size="0.15 0.15 0.15" rgba="1 0 0 1"/>
    </body>
  </worldbody>
</mujoco>)";

bool uniform(const std::vector<uint8_t>& rgb) {
  for (size_t i = 3; i < rgb.size(); ++i)
    if (rgb[i] != rgb[i % 3]) return false;
  return true;
}

// Pixels that differ (a count, so that a failure prints a number, not two images).
int changed_pixels(const std::vector<uint8_t>& a, const std::vector<uint8_t>& b) {
  if (a.size() != b.size()) return -1;
  int n = 0;
  for (size_t i = 0; i < a.size(); i += 3) n += a[i] != b[i] || a[i + 1] != b[i + 1] || a[i + 2] != b[i + 2];
  return n;
}

}  // namespace

TEST_CASE("offscreen frames are deterministic and follow the state", "[render]") {
  auto m = load_model_from_xml(kScene, "render-test");
  auto d = make_data(m.get());
  mj_forward(m.get(), d.get());
  render::OffscreenRenderer r(m.get(), 96, 64);  // not square: catches a swapped width/height
  CHECK(r.width() == 96);
  CHECK(r.height() == 64);
  std::vector<uint8_t> a(96 * 64 * 3), b(a.size()), c(a.size());
  r.render(d.get(), "front", a.data());
  r.render(d.get(), "front", b.data());
  CHECK(changed_pixels(a, b) == 0);
  CHECK_FALSE(uniform(a));

  // Row 0 is the top: the camera looks level from above the box, so the red box sits in the
  // lower half of the frame; its centre column is the middle one.
  struct Red {
    int top = 0, bottom = 0;
    double mean_x = 0;
  };
  const auto red = [](const std::vector<uint8_t>& img) {
    Red r;
    for (int y = 0; y < 64; ++y)
      for (int x = 0; x < 96; ++x) {
        const uint8_t* p = &img[size_t(y * 96 + x) * 3];
        if (p[0] > 100 && p[1] < 50 && p[2] < 50) ++(y < 32 ? r.top : r.bottom), r.mean_x += x;
      }
    if (r.top + r.bottom) r.mean_x /= r.top + r.bottom;
    return r;
  };
  const Red ra = red(a);
  CHECK(ra.bottom > 100);
  CHECK(ra.top < ra.bottom / 4);
  CHECK(std::abs(ra.mean_x - 47.5) < 6);

  d->qpos[0] += 0.5;  // the box slides half a metre to the right
  mj_forward(m.get(), d.get());
  r.render(d.get(), "front", c.data());
  CHECK(changed_pixels(a, c) > 200);  // 470 of 6144 here
  CHECK(red(c).mean_x > ra.mean_x + 10);  // to the right in the image too (no mirroring)

  // The free camera and a second renderer on this thread, taking turns.
  render::OffscreenRenderer r2(m.get(), 32, 32);
  std::vector<uint8_t> f(32 * 32 * 3), f2(f.size());
  r2.render(d.get(), "", f.data());
  r.render(d.get(), "front", b.data());
  r2.render(d.get(), "free", f2.data());
  CHECK(changed_pixels(b, c) == 0);
  CHECK(changed_pixels(f, f2) == 0);
  CHECK_FALSE(uniform(f));
}

TEST_CASE("render size and camera errors say what to do", "[render]") {
  auto m = load_model_from_xml(kScene, "render-test");
  auto d = make_data(m.get());
  mj_forward(m.get(), d.get());
  CHECK_THROWS_AS(render::OffscreenRenderer(m.get(), 256, 64), std::runtime_error);
  CHECK_THROWS_WITH(render::OffscreenRenderer(m.get(), 64, 200), Catch::Contains("64x200") && Catch::Contains("offheight=\"200\""));
  render::OffscreenRenderer r(m.get(), 16, 16);
  std::vector<uint8_t> img(16 * 16 * 3);
  CHECK_THROWS_AS(r.render(d.get(), "back", img.data()), std::invalid_argument);
  CHECK_THROWS_WITH(r.render(d.get(), "back", img.data()), Catch::Contains("'back'") && Catch::Contains("front"));
  r.render(d.get(), "front", img.data());  // still usable after a refused call
}

TEST_CASE("write_png writes a PNG atomically and names the path on failure", "[render]") {
  const auto dir = std::filesystem::temp_directory_path() / ("otql-render-" + std::to_string(::getpid()));
  std::filesystem::create_directories(dir);
  std::vector<uint8_t> img(5 * 3 * 3);
  for (size_t i = 0; i < img.size(); ++i) img[i] = uint8_t(i * 17);
  const std::string path = (dir / "frame.png").string();
  render::write_png(path, img.data(), 5, 3);
  std::ifstream in(path, std::ios::binary);
  char sig[8] = {0};
  in.read(sig, 8);
  CHECK(std::string(sig, 8) == std::string("\x89PNG\r\n\x1a\n", 8));
  for (const auto& e : std::filesystem::directory_iterator(dir))
    CHECK(e.path().filename().string().find(".tmp") == std::string::npos);
  const std::string bad = (dir / "no-such-dir" / "frame.png").string();
  CHECK_THROWS_WITH(render::write_png(bad, img.data(), 5, 3), Catch::Contains(bad));
  std::filesystem::remove_all(dir);
}

TEST_CASE("a point-maze task renders", "[render]") {
  auto env = make_task("pointmaze-medium-task1");
  float obs[2];
  env->reset(0, obs);
  REQUIRE(env->mj_model() != nullptr);
  REQUIRE(env->mj_data() != nullptr);
  render::OffscreenRenderer r(env->mj_model(), 64, 64);
  std::vector<uint8_t> img(64 * 64 * 3);
  r.render(env->mj_data(), "", img.data());
  CHECK_FALSE(uniform(img));
}
