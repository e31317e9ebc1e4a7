// Pictures of pairs for people: the scene cloud seen from a camera with the
// query poses drawn as dots coloured by label (red: collision, green: free).
#pragma once

#include <vector>

#include "core/common/png_writer.h"
#include "core/world/camera.h"
#include "core/world/pair.h"

namespace scn {

// Splats the scene cloud (shaded by height) and the query translations
// into an image from `camera`; `scores` (optional, one per query) colours
// queries by predicted probability instead of label.
RgbImage DrawPairPicture(const PairSample& pair, const Camera& camera,
                         const std::vector<float>* scores = nullptr);

}  // namespace scn
