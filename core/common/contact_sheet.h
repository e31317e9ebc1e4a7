// A sheet of pictures for people (the planner's and the demo's run
// pictures side by side): tiles scaled to one width, captions above them.
#pragma once

#include <string>
#include <vector>

#include "core/common/png_writer.h"

namespace scn {

// Tiles of `tile_width` pixels (aspect kept, box-filtered), `columns` per
// row, each with its caption above it; an empty image leaves its tile blank.
RgbImage ContactSheet(const std::vector<RgbImage>& images, const std::vector<std::string>& captions,
                      int columns, int tile_width);

}  // namespace scn
