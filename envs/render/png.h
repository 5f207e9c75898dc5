// PNG files of rendered frames (libpng), written atomically like every other result file.
#pragma once

#include <cstdint>
#include <string>

namespace otql::render {

// Writes height×width×3 RGB bytes (row 0 at the top) to `path`: the image is encoded in memory,
// then written to path + ".tmp.<pid>", fsynced and renamed, so a reader never sees half a file
// and no temp file stays behind. Throws std::runtime_error naming the path on failure.
void write_png(const std::string& path, const uint8_t* rgb, int width, int height);

}  // namespace otql::render
