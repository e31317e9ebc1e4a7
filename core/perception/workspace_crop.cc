#include "core/perception/workspace_crop.h"

#include "core/perception/depth_to_cloud.h"

namespace scn::perception {

absl::StatusOr<WorkspaceCropResult> CropToWorkspace(const PointCloud& cloud_B,
                                                    const WorkspaceCropOptions& options) {
  const Aabb& box = options.workspace_B;
  if (!box.min.allFinite() || !box.max.allFinite() || (box.min.array() > box.max.array()).any()) {
    return absl::InvalidArgumentError(
        "CropToWorkspace: workspace_B must be finite with min <= max on every axis");
  }
  WorkspaceCropResult result;
  result.num_input = cloud_B.rows();
  for (int64_t i = 0; i < cloud_B.rows(); ++i) {
    if (box.Contains(cloud_B.row(i).transpose().cast<double>())) {
      result.kept_index.push_back(int32_t(i));
    }
  }
  result.kept_B = SelectRows(cloud_B, result.kept_index);
  return result;
}

}  // namespace scn::perception
