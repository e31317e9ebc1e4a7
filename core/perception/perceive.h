// The whole perception pipeline on one depth frame:
//   depth -> cloud in B -> robot removed -> workspace crop -> table plane
//   -> object clusters -> target object cloud + normals, scene cloud,
// each stage timed. Thread-compatible: concurrent calls on different frames
// are safe (no shared state).
#pragma once

#include <array>
#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/perception/cluster_merge.h"
#include "core/perception/clustering.h"
#include "core/perception/depth_to_cloud.h"
#include "core/perception/mirror_completion.h"
#include "core/perception/robot_filter.h"
#include "core/perception/shape_completion.h"
#include "core/perception/table_plane.h"
#include "core/perception/target.h"
#include "core/perception/workspace_crop.h"
#include "core/robot/link_geometry.h"

namespace scn::perception {

struct PerceptionOptions {
  DepthToCloudOptions cloud;
  RobotFilterOptions robot;
  WorkspaceCropOptions workspace;
  TablePlaneOptions table;
  ClusterOptions clusters;
  ClusterMergeOptions merge;  // stacked clusters become one object (cluster_merge.h)
  TargetOptions target;
  ShapeCompletionOptions completion;  // the hidden surface of each object (shape_completion.h)
  // The hidden surface by a half turn about a vertical axis the image
  // places (mirror_completion.h) where one passes, the hull completion
  // above where none does. Off: the hull completion for every object.
  bool mirror_completion = false;
  MirrorCompletionOptions mirror;
  bool select_target = true;  // false: stop after clustering (no target, no normals)
};

// What each pixel of the frame became (PerceptionResult::pixel_label); a
// value >= 0 is a cluster index.
enum PixelLabel : int32_t {
  kLabelNoReturn = -1,       // no depth, or outside the depth range
  kLabelRobot = -2,          // within the margin of a link
  kLabelOutsideWorkspace = -3,
  kLabelTable = -4,
  kLabelBelowTable = -5,
  kLabelUnclustered = -6,    // above the table, in no kept cluster
};

// Milliseconds per stage.
struct StageTimes {
  double cloud_ms = 0, robot_ms = 0, crop_ms = 0, table_ms = 0, cluster_ms = 0, target_ms = 0;
  double total_ms = 0;
};

struct PerceptionResult {
  // Per-stage counts.
  int64_t num_pixels = 0;
  int64_t num_points = 0;          // after stage 1
  int64_t num_robot_points = 0;    // removed by stage 2
  std::array<int64_t, panda::kNumLinks> robot_points_per_link{};
  int64_t num_outside_workspace = 0;  // removed by stage 3
  int64_t num_table_points = 0;
  int64_t num_below_table = 0;
  int64_t num_object_points = 0;   // above the table
  int64_t num_unclustered = 0;
  int num_merged_clusters = 0;  // stacked clusters merged into another

  Plane table_B;
  PointCloud objects_B;           // the points above the table, n x 3 in B
  std::vector<Cluster> clusters;  // indexing objects_B
  bool has_target = false;
  TargetResult target;            // when has_target
  std::vector<int32_t> pixel_label;  // width * height, row-major: PixelLabel or cluster index
  StageTimes times;      // wall clock
  // CPU time of the calling thread, which runs every stage: the cost apart
  // from waiting for a core on a loaded machine.
  StageTimes cpu_times;
};

// Runs every stage on `frame` with the links of `model`. Errors: each
// stage's (InvalidArgument for a bad frame or options, NotFound when there is
// no table plane, or, with select_target, no object cluster).
absl::StatusOr<PerceptionResult> Perceive(const DepthFrame& frame,
                                          const panda::LinkCollisionModel& model,
                                          const PerceptionOptions& options = {});

}  // namespace scn::perception
