// The FCL bounding-volume hierarchy every mesh check builds (ground truth
// and the reconstruction baselines alike). Internal: it exposes FCL types,
// so only .cc files that already talk to FCL include it.
#pragma once

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>

#include <memory>
#include <vector>

#include "core/geometry/types.h"

namespace scn::internal {

using ObbrssBvh = fcl::BVHModel<fcl::OBBRSSd>;

// The mesh's triangles in its own frame, as an OBBRSS hierarchy with its
// local AABB computed. An empty mesh gives an empty model.
std::shared_ptr<ObbrssBvh> BuildObbrssBvh(const TriangleMesh& mesh);

// One vertex index per connected shell (see CollisionScene's containment test).
std::vector<int> MeshShellRepresentatives(const TriangleMesh& mesh);

}  // namespace scn::internal
