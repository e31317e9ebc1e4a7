// Stage 3: keeps the points inside the workspace, an axis-aligned box in the
// robot base frame B (the table and what stands on it, not the floor, walls
// or people beside the cell).
#pragma once

#include <cstdint>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn::perception {

struct WorkspaceCropOptions {
  // Metres, in B. The default is the Panda's reach in front of its base down
  // to 10 cm below the base (a table top at about base height): x in
  // [0, 1.2], y in [-0.9, 0.9], z in [-0.1, 0.8].
  Aabb workspace_B{Vec3(0.0, -0.9, -0.1), Vec3(1.2, 0.9, 0.8)};
};

struct WorkspaceCropResult {
  PointCloud kept_B;                // rows inside the box (bounds included)
  std::vector<int32_t> kept_index;  // their rows in the input
  int64_t num_input = 0;
  int64_t num_removed() const { return num_input - int64_t(kept_index.size()); }
};

// InvalidArgument for a box that is not finite or has min > max on an axis.
absl::StatusOr<WorkspaceCropResult> CropToWorkspace(const PointCloud& cloud_B,
                                                    const WorkspaceCropOptions& options = {});

}  // namespace scn::perception
