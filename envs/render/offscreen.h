// Offscreen RGB frames of a MuJoCo scene through OSMesa (software GL, no display needed): the
// pixel observations and pictures of the manipulation suite.
#pragma once

#include <mujoco/mujoco.h>

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

// OSMesa's handle (GL/osmesa.h), declared here so that users do not pull in the GL headers.
typedef struct osmesa_context* OSMesaContext;

namespace otql::render {

// One renderer per thread (an OSMesa context is current per thread). Several renderers may
// share a thread: each render() makes its own context current first.
class OffscreenRenderer {
 public:
  // Renders `m` (which must outlive the renderer) at width×height. The frame is drawn into
  // MuJoCo's offscreen buffer, whose size is the model's <visual><global offwidth offheight>
  // (default 640×480): a larger size throws std::runtime_error saying what to set.
  // `samples`: multisampling (anti-aliasing) of the offscreen buffer; −1 keeps the model's
  // <visual><quality offsamples> (MuJoCo's default 4, ~3× the cost of 0 at 64×64).
  OffscreenRenderer(const mjModel* m, int width, int height, int samples = -1);
  ~OffscreenRenderer();
  OffscreenRenderer(const OffscreenRenderer&) = delete;
  OffscreenRenderer& operator=(const OffscreenRenderer&) = delete;

  // Writes height×width×3 bytes (RGB, row-major, row 0 at the top) of `d` as seen from
  // `camera`: a camera name of the model, or "" / "free" for the default free camera; an
  // unknown name throws std::invalid_argument listing the model's cameras. The poses in `d`
  // (xpos, xmat, geom_xpos, cam_xpos, ...) must be current: run mj_forward (or mj_kinematics and
  // mj_camlight) after changing qpos.
  void render(const mjData* d, const std::string& camera, uint8_t* rgb);
  // The same with a camera id: 0..m->ncam-1, or -1 for the free camera (unnamed cameras too).
  void render(const mjData* d, int camera_id, uint8_t* rgb);
  // With a hook that may edit the abstract scene before it is drawn (e.g. colour geoms by a
  // state that lives outside the model, such as the puzzle's button lights).
  void render(const mjData* d, int camera_id, uint8_t* rgb, const std::function<void(mjvScene&)>& decorate);

  int width() const { return width_; }
  int height() const { return height_; }

 private:
  void make_current();
  void release() noexcept;  // frees what has been made so far (destructor, failing constructor)

  const mjModel* m_;
  int width_, height_;
  OSMesaContext gl_ = nullptr;
  std::vector<uint8_t> gl_buffer_;  // OSMesa's own RGBA framebuffer (unused: we draw offscreen)
  bool scene_made_ = false, context_made_ = false;
  mjvScene scn_;
  mjvOption opt_;
  mjrContext con_;
  mjvCamera free_cam_;
  std::vector<uint8_t> row_;  // one row, for the vertical flip
};

// The model's camera names, ", "-separated ("(none)" without cameras); unnamed ones as #id.
std::string camera_names(const mjModel* m);

}  // namespace otql::render
