#include "core/perception/normals.h"

#include <pcl/features/normal_3d.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <exception>
#include <string>

#include "core/perception/pcl_cloud.h"

namespace scn::perception {

absl::StatusOr<NormalResult> EstimateNormals(const PointCloud& cloud_B, const Vec3& viewpoint_B,
                                             const NormalOptions& options) {
  if (options.k < 0 || (options.k == 0 && !(std::isfinite(options.radius_m) &&
                                            options.radius_m > 0))) {
    return absl::InvalidArgumentError(
        "EstimateNormals: give k > 0 or a finite radius_m > 0 (k = 0)");
  }
  if (!cloud_B.allFinite() || !viewpoint_B.allFinite()) {
    return absl::InvalidArgumentError("EstimateNormals: non-finite point or viewpoint");
  }
  NormalResult result;
  result.normals_B.resize(cloud_B.rows(), 3);
  if (cloud_B.rows() == 0) return result;

  pcl::PointCloud<pcl::Normal> normals;
  try {
    const auto cloud = internal::ToPcl(cloud_B);
    pcl::NormalEstimation<pcl::PointXYZ, pcl::Normal> ne;
    ne.setInputCloud(cloud);
    ne.setSearchMethod(pcl::make_shared<pcl::search::KdTree<pcl::PointXYZ>>());
    if (options.k > 0) {
      ne.setKSearch(options.k);
    } else {
      ne.setRadiusSearch(options.radius_m);
    }
    // PCL flips each normal to face the viewpoint.
    ne.setViewPoint(float(viewpoint_B.x()), float(viewpoint_B.y()), float(viewpoint_B.z()));
    ne.compute(normals);
  } catch (const std::exception& e) {
    return absl::InternalError(std::string("EstimateNormals: PCL: ") + e.what());
  }
  if (int64_t(normals.size()) != cloud_B.rows()) {
    return absl::InternalError("EstimateNormals: PCL returned a different number of normals");
  }
  for (int64_t i = 0; i < cloud_B.rows(); ++i) {
    const pcl::Normal& n = normals[size_t(i)];
    Vec3f v(n.normal_x, n.normal_y, n.normal_z);
    if (!v.allFinite() || v.norm() < 0.5f) {
      // Too few neighbours: PCL leaves NaN. Face the camera instead.
      v = (viewpoint_B.cast<float>() - cloud_B.row(i).transpose()).normalized();
      ++result.num_fallback;
    } else {
      v.normalize();
    }
    result.normals_B.row(i) = v.transpose();
  }
  return result;
}

}  // namespace scn::perception
