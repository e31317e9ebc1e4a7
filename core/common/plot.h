// A small line-plot rasteriser for training curves and PR curves: axes,
// "nice" ticks with labels, grid, several named series with a legend, a
// title and axis labels, drawn with a built-in 5 x 7 bitmap font (printable
// ASCII). Output is an RgbImage (png_writer.h).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/common/png_writer.h"

namespace scn {

struct PlotSeries {
  std::string name;       // legend entry; empty: not in the legend
  std::vector<double> x;  // same length as y; NaN/inf points break the line
  std::vector<double> y;
  // Colour; {-1, ...} picks the next palette colour.
  std::array<int, 3> color{-1, -1, -1};
  int thickness = 2;     // pixels
  bool markers = false;  // also draw a small square at every point
};

enum class LegendPosition { kTopRight, kTopLeft, kBottomRight, kBottomLeft };

struct PlotOptions {
  int width = 800;  // pixels of the whole plot, margins included
  int height = 500;
  std::string title;
  std::string x_label;
  std::string y_label;
  // Axis ranges; NaN takes the data range (padded a little on y).
  double x_min = std::numeric_limits<double>::quiet_NaN();
  double x_max = std::numeric_limits<double>::quiet_NaN();
  double y_min = std::numeric_limits<double>::quiet_NaN();
  double y_max = std::numeric_limits<double>::quiet_NaN();
  bool legend = true;
  LegendPosition legend_position = LegendPosition::kTopRight;
  bool grid = true;
};

// Draws the plot into `image` with its top-left corner at (x0, y0); the plot
// occupies options.width x options.height pixels (clipped to the image).
void DrawLinePlot(const std::vector<PlotSeries>& series, const PlotOptions& options,
                  RgbImage* image, int x0 = 0, int y0 = 0);
RgbImage RenderLinePlot(const std::vector<PlotSeries>& series, const PlotOptions& options);
absl::Status WriteLinePlot(const std::string& path, const std::vector<PlotSeries>& series,
                           const PlotOptions& options);

// Text in the built-in font: (x, y) is the top-left corner; glyphs are
// 5 x 7 pixels on a 6 x 9 cell, times `scale`. Unknown characters draw '?'.
void DrawText(RgbImage* image, int x, int y, const std::string& text, std::array<uint8_t, 3> color,
              int scale = 1);
int TextWidth(const std::string& text, int scale = 1);
// The plots' series colours, cycling.
std::array<uint8_t, 3> PaletteColor(int index);
int TextHeight(int scale = 1);

// Tick positions: "nice" values (1, 2, 5 x 10^k steps) covering [lo, hi],
// about `target` of them.
std::vector<double> NiceTicks(double lo, double hi, int target = 6);

}  // namespace scn
