#include "core/world/pictures.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace scn {
namespace {

// Z-buffered square splat.
void Splat(RgbImage* img, std::vector<float>* zbuf, double u, double v, double z, int radius,
           uint8_t r, uint8_t g, uint8_t b) {
  const int cu = static_cast<int>(std::lround(u)), cv = static_cast<int>(std::lround(v));
  for (int dv = -radius; dv <= radius; ++dv)
    for (int du = -radius; du <= radius; ++du) {
      const int x = cu + du, y = cv + dv;
      if (x < 0 || y < 0 || x >= img->width || y >= img->height) continue;
      float& zb = (*zbuf)[size_t(y) * img->width + x];
      if (z >= zb) continue;
      zb = static_cast<float>(z);
      img->Set(x, y, r, g, b);
    }
}

}  // namespace

RgbImage DrawPairPicture(const PairSample& pair, const Camera& camera,
                         const std::vector<float>* scores) {
  const int W = camera.intrinsics.width, H = camera.intrinsics.height;
  RgbImage img(W, H, 250);
  std::vector<float> zbuf(size_t(W) * H, std::numeric_limits<float>::infinity());
  const auto uvz = Project(pair.scene_cloud_M, camera);
  for (int64_t i = 0; i < uvz.rows(); ++i) {
    if (uvz(i, 2) <= 0) continue;
    // Table points light grey, object points coloured by height so the
    // objects stand out from the table.
    const double z = pair.scene_cloud_M(i, 2);
    uint8_t r = 205, g = 205, b = 210;
    if (z > 0.004) ColorRamp(0.15 + 0.6 * std::clamp(z / 0.25, 0.0, 1.0), &r, &g, &b);
    Splat(&img, &zbuf, uvz(i, 0), uvz(i, 1), uvz(i, 2), 1, r, g, b);
  }
  PointCloud t(pair.poses.rows(), 3);
  for (int64_t i = 0; i < pair.poses.rows(); ++i) t.row(i) = pair.poses.block<1, 3>(i, 0);
  const auto q = Project(t, camera);
  for (int64_t i = 0; i < q.rows(); ++i) {
    if (q(i, 2) <= 0) continue;
    uint8_t r, g, b;
    if (scores) {
      const double p = (*scores)[i];
      r = static_cast<uint8_t>(255 * p);
      g = static_cast<uint8_t>(200 * (1 - p));
      b = 40;
    } else if (pair.labels[i]) {
      r = 230, g = 20, b = 20;
    } else {
      r = 20, g = 190, b = 40;
    }
    // Queries are drawn over the cloud so they stay visible.
    Splat(&img, &zbuf, q(i, 0), q(i, 1), q(i, 2) - 10.0, 2, r, g, b);
  }
  return img;
}

}  // namespace scn
