#include "core/perception/label_image.h"

#include <array>
#include <string>

#include "core/common/plot.h"
#include "core/perception/perceive.h"

namespace scn::perception {
namespace {

using Rgb = std::array<uint8_t, 3>;

// Clearly separable colours for clusters, none grey, red or black.
constexpr Rgb kClusterColors[] = {{31, 119, 180}, {44, 160, 44},  {255, 127, 14}, {148, 103, 189},
                                  {23, 190, 207}, {188, 189, 34}, {227, 119, 194}, {140, 86, 75},
                                  {0, 90, 50},    {90, 0, 160}};
constexpr int kNumClusterColors = sizeof(kClusterColors) / sizeof(kClusterColors[0]);

Rgb ColorOf(int32_t label) {
  if (label >= 0) return kClusterColors[label % kNumClusterColors];
  switch (label) {
    case kLabelRobot: return {220, 20, 20};
    case kLabelOutsideWorkspace: return {70, 70, 70};
    case kLabelTable: return {190, 190, 190};
    case kLabelBelowTable: return {120, 120, 150};
    case kLabelUnclustered: return {255, 255, 255};
    default: return {0, 0, 0};  // no return
  }
}

}  // namespace

absl::StatusOr<RgbImage> DrawPixelLabels(const std::vector<int32_t>& pixel_label, int width,
                                         int height, bool legend) {
  if (width <= 0 || height <= 0 || pixel_label.size() != size_t(width) * size_t(height)) {
    return absl::InvalidArgumentError("DrawPixelLabels: labels must be width * height values");
  }
  RgbImage image(width, height, 0);
  for (size_t i = 0; i < pixel_label.size(); ++i) {
    const Rgb c = ColorOf(pixel_label[i]);
    image.Set(int(i % width), int(i / width), c[0], c[1], c[2]);
  }
  if (legend) {
    const std::pair<int32_t, const char*> entries[] = {
        {0, "clusters (colours)"}, {kLabelTable, "table"},
        {kLabelRobot, "robot (removed)"}, {kLabelOutsideWorkspace, "outside workspace"},
        {kLabelBelowTable, "below table"}, {kLabelUnclustered, "unclustered"},
        {kLabelNoReturn, "no return"}};
    const int line = TextHeight(1) + 3;
    int y = 4;
    for (const auto& [label, text] : entries) {
      const Rgb c = ColorOf(label);
      for (int dy = 0; dy < line - 3; ++dy)
        for (int dx = 0; dx < 9; ++dx) image.Set(4 + dx, y + dy, c[0], c[1], c[2]);
      DrawText(&image, 16, y, text, {255, 255, 255});
      y += line;
    }
  }
  return image;
}

}  // namespace scn::perception
