#include "core/common/bar_chart.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/common/plot.h"

namespace scn {
namespace {

constexpr std::array<uint8_t, 3> kInk{40, 40, 40};
constexpr std::array<uint8_t, 3> kAxis{150, 150, 150};

void FillRect(RgbImage* im, int x0, int y0, int x1, int y1, std::array<uint8_t, 3> c) {
  for (int y = std::max(0, y0); y < std::min(im->height, y1); ++y)
    for (int x = std::max(0, x0); x < std::min(im->width, x1); ++x) im->Set(x, y, c[0], c[1], c[2]);
}

// Short labels: integers as they are, others with 3 significant digits.
std::string Label(double v) {
  char buf[32];
  if (!std::isfinite(v)) return "-";
  if (std::abs(v - std::round(v)) < 1e-9 && std::abs(v) < 1e9) {
    std::snprintf(buf, sizeof(buf), "%.0f", v);
  } else {
    std::snprintf(buf, sizeof(buf), "%.3g", v);
  }
  return buf;
}

}  // namespace

RgbImage RenderBarChart(const std::vector<BarGroup>& groups, const BarChartOptions& o) {
  const int columns = std::max(1, std::min<int>(o.columns, static_cast<int>(groups.size())));
  const int rows = std::max<int>(1, (static_cast<int>(groups.size()) + columns - 1) / columns);
  const int title_h = o.title.empty() ? 8 : TextHeight(2) + 16;
  const int legend_h = TextHeight(1) + 14;
  RgbImage im(columns * o.panel_width, title_h + legend_h + rows * o.panel_height);
  if (!o.title.empty()) {
    DrawText(&im, (im.width - TextWidth(o.title, 2)) / 2, 8, o.title, kInk, 2);
  }
  // Legend: one swatch per series.
  int lx = 10;
  for (size_t s = 0; s < o.series.size(); ++s) {
    const auto c = PaletteColor(static_cast<int>(s));
    FillRect(&im, lx, title_h + 2, lx + 12, title_h + 2 + TextHeight(1), c);
    DrawText(&im, lx + 16, title_h + 3, o.series[s], kInk);
    lx += 16 + TextWidth(o.series[s]) + 18;
  }
  for (size_t g = 0; g < groups.size(); ++g) {
    const int px = static_cast<int>(g % columns) * o.panel_width;
    const int py = title_h + legend_h + static_cast<int>(g / columns) * o.panel_height;
    const BarGroup& group = groups[g];
    DrawText(&im, px + (o.panel_width - TextWidth(group.title)) / 2, py + 4, group.title, kInk);
    const int top = py + 4 + TextHeight(1) + TextHeight(1) + 8;  // room for the value labels
    const int bottom = py + o.panel_height - 12;
    const int left = px + 14, right = px + o.panel_width - 14;
    double vmax = 0;
    for (double v : group.values)
      if (std::isfinite(v)) vmax = std::max(vmax, v);
    FillRect(&im, left, bottom, right, bottom + 1, kAxis);
    const int n = std::max<int>(1, static_cast<int>(group.values.size()));
    const int slot = (right - left) / n;
    const int bar = std::max(4, slot * 2 / 3);
    for (int s = 0; s < static_cast<int>(group.values.size()); ++s) {
      const double v = group.values[s];
      const int x0 = left + s * slot + (slot - bar) / 2;
      const int h = vmax > 0 && std::isfinite(v) && v > 0
                        ? static_cast<int>(std::lround((bottom - top) * v / vmax))
                        : 0;
      FillRect(&im, x0, bottom - h, x0 + bar, bottom, PaletteColor(s));
      const std::string label = Label(v);
      DrawText(&im, x0 + (bar - TextWidth(label)) / 2, bottom - h - TextHeight(1) - 3, label,
               kInk);
    }
  }
  return im;
}

absl::Status WriteBarChart(const std::string& path, const std::vector<BarGroup>& groups,
                           const BarChartOptions& options) {
  return WritePng(path, RenderBarChart(groups, options));
}

}  // namespace scn
