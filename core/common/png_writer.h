// Minimal PNG output for the pictures the tools draw (depth images, scene
// renders, plots). Images are row-major, 8-bit RGB.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"

namespace scn {

struct RgbImage {
  int width = 0;
  int height = 0;
  std::vector<uint8_t> rgb;  // width * height * 3, row-major, top row first

  RgbImage() = default;
  RgbImage(int w, int h, uint8_t fill = 255) : width(w), height(h), rgb(size_t(w) * h * 3, fill) {}
  void Set(int x, int y, uint8_t r, uint8_t g, uint8_t b) {
    if (x < 0 || y < 0 || x >= width || y >= height) return;
    uint8_t* p = &rgb[(size_t(y) * width + x) * 3];
    p[0] = r;
    p[1] = g;
    p[2] = b;
  }
};

absl::Status WritePng(const std::string& path, const RgbImage& image);
// Any PNG libpng reads, as 8-bit RGB (alpha composed over white). NotFound
// for a missing file, InvalidArgument for one that is not a PNG.
absl::StatusOr<RgbImage> ReadPng(const std::string& path);


// Maps t in [0, 1] to a perceptual colour ramp (dark blue to yellow).
void ColorRamp(double t, uint8_t* r, uint8_t* g, uint8_t* b);

}  // namespace scn
