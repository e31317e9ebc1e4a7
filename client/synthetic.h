// Synthetic clouds and poses for demos, load tests and service tests:
// deterministic for a seed, in the learned model's frame conventions (table
// top at z = 0, table 1.0 x 1.6 m centred at the origin).
#pragma once

#include <cstdint>
#include <vector>

#include "core/geometry/types.h"

namespace scn::client {

// n points: 60% on the table top, the rest on the surfaces of a few boxes
// standing on it. Frame M.
PointCloud SyntheticTableScene(int64_t n, uint64_t seed = 1);
// n points on the surface of a box of full edge lengths `size`, centred on
// the origin of its own frame O.
PointCloud SyntheticBoxObject(int64_t n, const Vec3& size = Vec3(0.06, 0.04, 0.10),
                              uint64_t seed = 2);
// n poses X_MO (n x 12) with uniform rotations and translations uniform in
// x in [-0.45, 0.45], y in [-0.75, 0.75], z in [z_min, z_max].
std::vector<float> RandomPoses(int64_t n, uint64_t seed = 3, double z_min = 0.0,
                               double z_max = 0.28);

}  // namespace scn::client
