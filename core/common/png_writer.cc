#include "core/common/png_writer.h"

#include <png.h>

#include <algorithm>
#include <cmath>
#include <cstdio>

namespace scn {

absl::Status WritePng(const std::string& path, const RgbImage& image) {
  if (image.width <= 0 || image.height <= 0 ||
      image.rgb.size() != size_t(image.width) * image.height * 3) {
    return absl::InvalidArgumentError("WritePng: image has inconsistent size");
  }
  FILE* f = std::fopen(path.c_str(), "wb");
  if (!f) return absl::NotFoundError("WritePng: cannot open " + path + " for writing");
  png_structp png = png_create_write_struct(PNG_LIBPNG_VER_STRING, nullptr, nullptr, nullptr);
  png_infop info = png ? png_create_info_struct(png) : nullptr;
  if (!png || !info) {
    std::fclose(f);
    png_destroy_write_struct(&png, &info);
    return absl::InternalError("WritePng: libpng init failed");
  }
  if (setjmp(png_jmpbuf(png))) {
    png_destroy_write_struct(&png, &info);
    std::fclose(f);
    return absl::InternalError("WritePng: libpng failed writing " + path);
  }
  png_init_io(png, f);
  png_set_IHDR(png, info, image.width, image.height, 8, PNG_COLOR_TYPE_RGB, PNG_INTERLACE_NONE,
               PNG_COMPRESSION_TYPE_DEFAULT, PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  for (int y = 0; y < image.height; ++y) {
    png_write_row(png, const_cast<png_bytep>(&image.rgb[size_t(y) * image.width * 3]));
  }
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  std::fclose(f);
  return absl::OkStatus();
}

void ColorRamp(double t, uint8_t* r, uint8_t* g, uint8_t* b) {
  // Piecewise-linear approximation of viridis.
  static const double kStops[5][3] = {
      {68, 1, 84}, {59, 82, 139}, {33, 145, 140}, {94, 201, 98}, {253, 231, 37}};
  if (!(t >= 0)) t = 0;
  t = std::min(1.0, t) * 4.0;
  const int i = std::min(3, static_cast<int>(t));
  const double f = t - i;
  *r = static_cast<uint8_t>(kStops[i][0] + f * (kStops[i + 1][0] - kStops[i][0]));
  *g = static_cast<uint8_t>(kStops[i][1] + f * (kStops[i + 1][1] - kStops[i][1]));
  *b = static_cast<uint8_t>(kStops[i][2] + f * (kStops[i + 1][2] - kStops[i][2]));
}

absl::StatusOr<RgbImage> ReadPng(const std::string& path) {
  FILE* f = std::fopen(path.c_str(), "rb");
  if (!f) return absl::NotFoundError("ReadPng: cannot open " + path);
  std::fclose(f);
  png_image image{};
  image.version = PNG_IMAGE_VERSION;
  if (!png_image_begin_read_from_file(&image, path.c_str())) {
    return absl::InvalidArgumentError("ReadPng: " + path + " is not a readable PNG: " +
                                      image.message);
  }
  image.format = PNG_FORMAT_RGB;
  RgbImage out(static_cast<int>(image.width), static_cast<int>(image.height));
  png_color white{255, 255, 255};
  if (!png_image_finish_read(&image, &white, out.rgb.data(), 0, nullptr)) {
    const std::string message = image.message;
    png_image_free(&image);
    return absl::InvalidArgumentError("ReadPng: " + path + ": " + message);
  }
  return out;
}

}  // namespace scn
