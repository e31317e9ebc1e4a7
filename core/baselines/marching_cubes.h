// Marching cubes over a ScalarGrid (our own derivation, no published table).
//
// The 256-case table is derived once, at static-initialisation time, from a
// face rule: on each cube face the crossed edges are joined by segments, and
// on an ambiguous face (diagonal corners alike) the segments cut off the
// inside corners, so inside corners never connect across a face. The rule
// depends only on the face's four corners, so the two cubes sharing a face
// always agree and the surface is watertight. Segments are directed (inside
// on a fixed side seen from outside the cube), chained into loops, and each
// loop fanned from a vertex whose diagonals stay off the cube faces (else
// from an added loop-centre vertex), which keeps the mesh 2-manifold.
//
// Output: one vertex per crossed grid edge (welded across the cubes sharing
// it), placed by linear interpolation; faces counter-clockwise seen from
// outside, so normals point from the inside (value < iso) to the outside.
// For a field whose boundary nodes are all outside the mesh is closed.
#pragma once

#include "core/baselines/point_field.h"
#include "core/geometry/types.h"

namespace scn::baselines {

// The iso-surface {value == iso} of `grid`, in the grid's frame (metres).
// Nodes with value < iso are inside. An empty mesh when no cell is crossed.
TriangleMesh MarchingCubes(const ScalarGrid& grid, float iso = 0.0f);

}  // namespace scn::baselines
