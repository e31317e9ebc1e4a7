// Synthetic pairs with an analytic label rule, for tests and profiling
// without the renderer: a table plane and a few axis-aligned boxes as the
// scene (surface points), a small box as the object (centred surface
// points), and random query poses in the volume. A query is labelled
// "collision" iff the object's centre is within the object's bounding
// radius of a scene box or below that radius above the table (z < r).
#pragma once

#include <cstdint>

#include "core/world/pair.h"

namespace scn {

struct SyntheticPairOptions {
  int scene_points = 32768;
  int object_points = 1024;
  int queries = 2048;
  int boxes = 3;
};

PairSample MakeSyntheticPair(uint64_t seed, const SyntheticPairOptions& options = {});

}  // namespace scn
