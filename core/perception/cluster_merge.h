// Stage 5b: clusters stacked over one footprint become one object. From a
// slanted view a bottle's neck and cap can be separated from its body by
// more than the cluster tolerance (the shoulder is seen edge-on), and become
// a cluster of their own; the planner would then try to grasp a fragment.
// Tabletop objects stand side by side, so a cluster whose points project
// (along the table normal) mostly inside another's footprint is part of it.
// A real stack of two objects is merged too (and then grasped as one),
// which is the safe side for a planner.
#pragma once

#include "core/perception/clustering.h"
#include "core/perception/table_plane.h"

namespace scn::perception {

struct ClusterMergeOptions {
  bool enabled = true;
  // A cluster merges into a larger one when at least this fraction of its
  // points project inside the larger one's footprint (convex hull of its
  // projection onto the table plane).
  double min_overlap = 0.5;
};

// Merges in place (`clusters` keeps its order rule: largest first, ties by
// first row; merged indices stay ascending). Returns the number of merges.
int MergeStackedClusters(const PointCloud& cloud_B, const Plane& table_B,
                         const ClusterMergeOptions& options, ClusterResult* clusters);

}  // namespace scn::perception
