// Grouped bar charts for benchmark summaries (counts and times per method):
// one panel per group, one bar per series in each, the value printed above
// its bar, drawn with plot.h's font. Output is an RgbImage (png_writer.h).
#pragma once

#include <string>
#include <vector>

#include "absl/status/status.h"
#include "core/common/png_writer.h"

namespace scn {

struct BarGroup {
  std::string title;           // e.g. "grasps succeeded"
  std::vector<double> values;  // one per series, same order as the names
};

struct BarChartOptions {
  std::string title;
  std::vector<std::string> series;  // legend entries (the methods)
  int panel_width = 220, panel_height = 220;  // pixels per group
  int columns = 4;                             // panels per row
};

RgbImage RenderBarChart(const std::vector<BarGroup>& groups, const BarChartOptions& options);
absl::Status WriteBarChart(const std::string& path, const std::vector<BarGroup>& groups,
                           const BarChartOptions& options);

}  // namespace scn
