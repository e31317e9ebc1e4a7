// The target object out of a fused surface (tsdf_fusion.h): the surface
// points above the table, clustered, the cluster nearest where the first
// view saw the target; and shape completion kept only where no view saw.
// The other points above the table are the fused neighbours.
//
// Frames: B the robot base. Units: metres.
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"
#include "core/perception/clustering.h"
#include "core/perception/shape_completion.h"
#include "core/perception/table_plane.h"
#include "core/perception/tsdf_fusion.h"

namespace scn::perception {

struct FusedTargetOptions {
  // Fused points at most this far above the table are the table's own
  // crossing (and a band of it around the object's foot).
  double min_height_m = 0.006;
  ClusterOptions clusters;
  ShapeCompletionOptions completion;
  // An inferred point is dropped where a view measured the volume: its
  // voxel holds a TSDF above this (the surface seen there, or free space).
  double seen_tsdf = -0.5;
};

struct FusedTarget {
  PointCloud points_B;           // measured by at least one view
  PointCloud normals_B;          // unit, outward
  std::vector<uint8_t> num_views;  // views that measured each point (the FusedSurface's)
  PointCloud inferred_points_B;  // shape completion where no view saw
  PointCloud inferred_normals_B;
  int64_t num_multi_view = 0;        // points measured by two views or more
  // Every other fused point above the table: the target's neighbours as
  // the views together saw them (the scene the checker gets near it).
  PointCloud others_B;
  int64_t num_inferred_dropped = 0;  // completion points a view contradicted or covered
};

// surface and volume from the same TsdfVolume; near_B: where the target
// was seen (its first view's centroid). NotFound when no cluster is left
// above the table; InvalidArgument for a non-finite near_B or a non-unit
// table normal; the clustering's and completion's errors.
absl::StatusOr<FusedTarget> FusedTargetSurface(const FusedSurface& surface,
                                               const TsdfVolume& volume, const Plane& table_B,
                                               const Vec3& near_B,
                                               const FusedTargetOptions& options = {});

}  // namespace scn::perception
