// A picture of what perception made of each pixel: clusters in distinct
// colours, the table grey, removed robot points red, points outside the
// workspace dark, no return black, with a legend.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/png_writer.h"

namespace scn::perception {

// pixel_label: width * height values, PerceptionResult::pixel_label's
// convention. InvalidArgument when the sizes disagree.
absl::StatusOr<RgbImage> DrawPixelLabels(const std::vector<int32_t>& pixel_label, int width,
                                         int height, bool legend = true);

}  // namespace scn::perception
