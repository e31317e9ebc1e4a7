#include "core/common/contact_sheet.h"

#include <algorithm>

#include "core/common/plot.h"

namespace scn {

RgbImage ContactSheet(const std::vector<RgbImage>& images, const std::vector<std::string>& captions,
                      int columns, int tile_width) {
  columns = std::max(1, columns);
  constexpr int kCaption = 22, kGap = 8;
  int tile_height = 1;
  for (const RgbImage& im : images)
    if (im.width > 0) tile_height = std::max(tile_height, im.height * tile_width / im.width);
  const int n = static_cast<int>(images.size());
  const int rows = std::max(1, (n + columns - 1) / columns);
  const int cols = std::max(1, std::min(columns, n));
  RgbImage sheet(cols * (tile_width + kGap) + kGap, rows * (tile_height + kCaption + kGap) + kGap);
  for (int k = 0; k < n; ++k) {
    const RgbImage& im = images[k];
    const int x0 = kGap + (k % columns) * (tile_width + kGap);
    const int y0 = kGap + (k / columns) * (tile_height + kCaption + kGap);
    if (k < static_cast<int>(captions.size())) {
      DrawText(&sheet, x0, y0 + 4, captions[k], {30, 30, 30}, 2);
    }
    if (im.width <= 0 || im.height <= 0) continue;
    const double scale = static_cast<double>(im.width) / tile_width;
    const int h = im.height * tile_width / im.width;
    // Box filter over the source pixels each tile pixel covers.
    for (int y = 0; y < h; ++y)
      for (int x = 0; x < tile_width; ++x) {
        const int sx0 = static_cast<int>(x * scale), sy0 = static_cast<int>(y * scale);
        const int sx1 = std::max(sx0 + 1, std::min(im.width, static_cast<int>((x + 1) * scale)));
        const int sy1 = std::max(sy0 + 1, std::min(im.height, static_cast<int>((y + 1) * scale)));
        int sum[3] = {0, 0, 0}, count = 0;
        for (int sy = sy0; sy < sy1; ++sy)
          for (int sx = sx0; sx < sx1; ++sx) {
            const uint8_t* p = &im.rgb[(size_t(sy) * im.width + sx) * 3];
            for (int c = 0; c < 3; ++c) sum[c] += p[c];
            ++count;
          }
        sheet.Set(x0 + x, y0 + kCaption + y, sum[0] / count, sum[1] / count, sum[2] / count);
      }
  }
  return sheet;
}

}  // namespace scn
