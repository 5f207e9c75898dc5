#include "envs/render/offscreen.h"

#include <GL/osmesa.h>

#include <algorithm>
#include <cstring>
#include <stdexcept>

namespace otql::render {

std::string camera_names(const mjModel* m) {
  if (m->ncam == 0) return "(none)";
  std::string out;
  for (int i = 0; i < m->ncam; ++i) {
    const char* n = mj_id2name(m, mjOBJ_CAMERA, i);
    if (i) out += ", ";
    out += n && *n ? std::string(n) : "#" + std::to_string(i);
  }
  return out;
}

OffscreenRenderer::OffscreenRenderer(const mjModel* m, int width, int height, int samples)
    : m_(m), width_(width), height_(height) {
  if (!m_) throw std::invalid_argument("OffscreenRenderer: null model");
  if (width_ < 1 || height_ < 1)
    throw std::invalid_argument("OffscreenRenderer: size " + std::to_string(width_) + "x" + std::to_string(height_) +
                                " must be at least 1x1");
  // MuJoCo draws into its offscreen framebuffer, sized once from the model; a larger viewport
  // would be clipped silently, so refuse it here with the fix.
  const int offw = m_->vis.global.offwidth, offh = m_->vis.global.offheight;
  if (width_ > offw || height_ > offh)
    throw std::runtime_error("OffscreenRenderer: " + std::to_string(width_) + "x" + std::to_string(height_) +
                             " exceeds the model's offscreen buffer " + std::to_string(offw) + "x" +
                             std::to_string(offh) + "; set <visual><global offwidth=\"" +
                             std::to_string(std::max(width_, offw)) + "\" offheight=\"" +
                             std::to_string(std::max(height_, offh)) + "\"/></visual> in the MJCF");
  gl_ = OSMesaCreateContextExt(OSMESA_RGBA, 24, 0, 0, nullptr);
  if (!gl_) throw std::runtime_error("OSMesa: cannot create an offscreen context");
  // From here on every failure frees what was made (the destructor does not run when a
  // constructor throws).
  try {
    gl_buffer_.assign(size_t(width_) * size_t(height_) * 4, 0);
    make_current();
    mjv_defaultScene(&scn_);
    mjv_makeScene(m_, &scn_, 2000);
    scene_made_ = true;
    mjv_defaultOption(&opt_);
    mjr_defaultContext(&con_);
    if (samples >= 0) {
      // mjr_makeContext reads the sample count from the model; a shallow copy of the struct with
      // another count (its arrays stay the model's, only read) changes it for this renderer alone.
      mjModel tuned = *m_;
      tuned.vis.quality.offsamples = samples;
      mjr_makeContext(&tuned, &con_, mjFONTSCALE_100);
    } else {
      mjr_makeContext(m_, &con_, mjFONTSCALE_100);
    }
    context_made_ = true;
    mjr_setBuffer(mjFB_OFFSCREEN, &con_);
    if (con_.currentBuffer != mjFB_OFFSCREEN || !con_.offFBO)
      throw std::runtime_error("OffscreenRenderer: MuJoCo could not make its offscreen framebuffer");
    mjv_defaultFreeCamera(m_, &free_cam_);
    row_.resize(size_t(width_) * 3);
  } catch (...) {
    release();
    throw;
  }
}

OffscreenRenderer::~OffscreenRenderer() { release(); }

void OffscreenRenderer::release() noexcept {
  if (!gl_) return;
  // The GL objects of con_ belong to our context: make it current before freeing them, since
  // another renderer of this thread may have been current last.
  OSMesaMakeCurrent(gl_, gl_buffer_.data(), GL_UNSIGNED_BYTE, width_, height_);
  if (context_made_) mjr_freeContext(&con_);
  if (scene_made_) mjv_freeScene(&scn_);
  context_made_ = scene_made_ = false;
  OSMesaDestroyContext(gl_);
  gl_ = nullptr;
}

void OffscreenRenderer::make_current() {
  if (!OSMesaMakeCurrent(gl_, gl_buffer_.data(), GL_UNSIGNED_BYTE, width_, height_))
    throw std::runtime_error("OSMesa: cannot make the offscreen context current");
}

void OffscreenRenderer::render(const mjData* d, const std::string& camera, uint8_t* rgb) {
  int id = -1;
  if (!camera.empty() && camera != "free") {
    id = mj_name2id(m_, mjOBJ_CAMERA, camera.c_str());
    if (id < 0)
      throw std::invalid_argument("unknown camera '" + camera + "'; the model's cameras: " + camera_names(m_) +
                                  " (or \"free\")");
  }
  render(d, id, rgb);
}

void OffscreenRenderer::render(const mjData* d, int camera_id, uint8_t* rgb) { render(d, camera_id, rgb, {}); }

void OffscreenRenderer::render(const mjData* d, int camera_id, uint8_t* rgb,
                               const std::function<void(mjvScene&)>& decorate) {
  if (!d || !rgb) throw std::invalid_argument("OffscreenRenderer::render: null data or output");
  if (camera_id < -1 || camera_id >= m_->ncam)
    throw std::invalid_argument("camera id " + std::to_string(camera_id) + " out of range; the model's cameras: " +
                                camera_names(m_));
  make_current();  // several renderers may take turns on this thread
  mjvCamera cam = free_cam_;
  if (camera_id >= 0) {
    mjv_defaultCamera(&cam);
    cam.type = mjCAMERA_FIXED;
    cam.fixedcamid = camera_id;
  }
  // mjv_updateScene takes a non-const mjData but only reads the state (poses, contacts) into
  // scn_; do not render an mjData that another thread is stepping.
  mjv_updateScene(m_, const_cast<mjData*>(d), &opt_, nullptr, &cam, mjCAT_ALL, &scn_);
  if (decorate) decorate(scn_);
  const mjrRect rect{0, 0, width_, height_};
  mjr_render(rect, &scn_, &con_);
  mjr_readPixels(rgb, nullptr, rect, &con_);
  // GL returns the bottom row first; images put the top row first.
  const size_t stride = size_t(width_) * 3;
  for (int top = 0, bottom = height_ - 1; top < bottom; ++top, --bottom) {
    uint8_t* a = rgb + size_t(top) * stride;
    uint8_t* b = rgb + size_t(bottom) * stride;
    std::memcpy(row_.data(), a, stride);
    std::memcpy(a, b, stride);
    std::memcpy(b, row_.data(), stride);
  }
}

}  // namespace otql::render
