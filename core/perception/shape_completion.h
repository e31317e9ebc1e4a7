// The hidden surface of an object seen from one side, inferred from the
// table it rests on. A depth camera sees an object's top and the faces
// toward it; a grasp needs the far face too (an antipodal pair closes on
// opposite faces), and a held object's cloud needs its bottom (placement
// checks it against the table).
//
// Assumption (documented, and what makes it cheap): the object stands on
// the table plane and does not overhang, so everything seen at height h
// above the table has matter under it, and its horizontal cross-section at
// height h is the convex hull of what is seen at h or above. Layer k
// (heights [k, k+1) * layer_m) gets the hull of the projections onto the
// table of every observed point at height >= k * layer_m; its wall is
// sampled at `spacing_m` with outward horizontal normals, and the lowest
// layer's hull is filled at the table height as the bottom (normal down).
// Cross-sections shrink upward, as on bottles and boxes; a convex hull is
// larger than a concave outline (a mug's handle side), which errs toward
// collision, never toward free space.
//
// Frames: everything in the robot base frame B; heights along the table's
// normal. Units: metres.
#pragma once

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/perception/table_plane.h"

namespace scn::perception {

struct ShapeCompletionOptions {
  double layer_m = 0.01;     // height of one cross-section
  double spacing_m = 0.004;  // distance between inferred points
  bool bottom = true;        // fill the footprint at the table height
  bool walls = true;         // false: the bottom only (another completion gave the sides)
  int max_points = 20000;    // inferred points at most (coarser spacing beyond)
};

struct CompletedSurface {
  PointCloud points_B;   // inferred points only (the observed ones are not repeated)
  PointCloud normals_B;  // unit, outward
  int num_layers = 0;
  double height_m = 0;   // the highest observed point above the table
};

// InvalidArgument for non-finite points, a non-unit table normal or bad
// options. An object with fewer than 3 points, or whose points project
// onto a line, gives an empty surface (nothing can be inferred).
absl::StatusOr<CompletedSurface> CompleteOnTable(const PointCloud& points_B, const Plane& table_B,
                                                 const ShapeCompletionOptions& options = {});

}  // namespace scn::perception
