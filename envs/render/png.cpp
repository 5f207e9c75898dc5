#include "envs/render/png.h"

#include <png.h>

#include <stdexcept>

#include "otql/core/files.h"

namespace otql::render {

void write_png(const std::string& path, const uint8_t* rgb, int width, int height) {
  if (!rgb || width < 1 || height < 1)
    throw std::runtime_error(path + ": cannot write a " + std::to_string(width) + "x" + std::to_string(height) +
                             " PNG");
  // libpng's simplified API reports errors through the png_image (no setjmp/longjmp across
  // C++ frames) and encodes to memory, so the atomic write is the usual one (otql/core/files).
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  image.width = png_uint_32(width);
  image.height = png_uint_32(height);
  image.format = PNG_FORMAT_RGB;
  const png_int_32 stride = png_int_32(width) * 3;
  png_alloc_size_t bytes = 0;
  // First call: the size of the encoded image; second call: the image.
  if (!png_image_write_to_memory(&image, nullptr, &bytes, 0, rgb, stride, nullptr))
    throw std::runtime_error(path + ": PNG encoding failed: " + image.message);
  std::string encoded(bytes, '\0');
  const bool ok = png_image_write_to_memory(&image, encoded.data(), &bytes, 0, rgb, stride, nullptr);
  png_image_free(&image);
  if (!ok) throw std::runtime_error(path + ": PNG encoding failed: " + image.message);
  encoded.resize(bytes);
  write_file_atomic(path, encoded);
}

}  // namespace otql::render
