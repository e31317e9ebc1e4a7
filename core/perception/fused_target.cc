#include "core/perception/fused_target.h"

#include <cmath>
#include <cstdint>
#include <vector>

#include "core/common/status.h"

namespace scn::perception {

absl::StatusOr<FusedTarget> FusedTargetSurface(const FusedSurface& surface,
                                               const TsdfVolume& volume, const Plane& table_B,
                                               const Vec3& near_B,
                                               const FusedTargetOptions& options) {
  if (!near_B.allFinite()) return absl::InvalidArgumentError("FusedTargetSurface: near_B");
  if (!(std::abs(table_B.normal_B.norm() - 1) < 1e-6)) {
    return absl::InvalidArgumentError("FusedTargetSurface: the table normal is not unit");
  }
  std::vector<int32_t> above;
  for (int64_t i = 0; i < surface.points_B.rows(); ++i) {
    const Vec3 p = surface.points_B.row(i).transpose().cast<double>();
    if (table_B.SignedDistance(p) > options.min_height_m) above.push_back(int32_t(i));
  }
  const PointCloud above_B = SelectRows(surface.points_B, above);
  SCN_ASSIGN_OR_RETURN(ClusterResult clusters, ExtractClusters(above_B, options.clusters));
  if (clusters.clusters.empty()) {
    return absl::NotFoundError("FusedTargetSurface: no cluster above the table");
  }
  size_t best = 0;
  for (size_t c = 1; c < clusters.clusters.size(); ++c) {
    if ((clusters.clusters[c].centroid_B - near_B).norm() <
        (clusters.clusters[best].centroid_B - near_B).norm())
      best = c;
  }
  std::vector<int32_t> rows;
  for (int32_t i : clusters.clusters[best].index) rows.push_back(above[size_t(i)]);
  FusedTarget out;
  std::vector<uint8_t> in_target(above.size(), 0);
  for (int32_t i : clusters.clusters[best].index) in_target[size_t(i)] = 1;
  std::vector<int32_t> others;
  for (size_t k = 0; k < above.size(); ++k)
    if (!in_target[k]) others.push_back(above[k]);
  out.others_B = SelectRows(surface.points_B, others);
  out.points_B = SelectRows(surface.points_B, rows);
  out.normals_B = SelectRows(surface.normals_B, rows);
  for (int32_t r : rows) {
    out.num_views.push_back(surface.num_views[size_t(r)]);
    out.num_multi_view += surface.num_views[size_t(r)] >= 2 ? 1 : 0;
  }

  SCN_ASSIGN_OR_RETURN(CompletedSurface completed,
                       CompleteOnTable(out.points_B, table_B, options.completion));
  std::vector<int32_t> keep;
  for (int64_t i = 0; i < completed.points_B.rows(); ++i) {
    double tsdf = 0;
    const bool seen =
        volume.Observed(completed.points_B.row(i).transpose().cast<double>(), &tsdf) &&
        tsdf > options.seen_tsdf;
    if (seen) {
      ++out.num_inferred_dropped;
    } else {
      keep.push_back(int32_t(i));
    }
  }
  out.inferred_points_B = SelectRows(completed.points_B, keep);
  out.inferred_normals_B = SelectRows(completed.normals_B, keep);
  return out;
}

}  // namespace scn::perception
