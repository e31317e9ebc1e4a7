#include "core/perception/table_plane.h"

#include <pcl/ModelCoefficients.h>
#include <pcl/PointIndices.h>
#include <pcl/sample_consensus/method_types.h>
#include <pcl/sample_consensus/model_types.h>
#include <pcl/segmentation/sac_segmentation.h>

#include <cmath>
#include <exception>
#include <string>

#include "absl/strings/str_format.h"
#include "core/perception/depth_to_cloud.h"
#include "core/perception/pcl_cloud.h"

namespace scn::perception {

absl::StatusOr<TablePlaneResult> FindTablePlane(const PointCloud& cloud_B, const Vec3& viewpoint_B,
                                                const TablePlaneOptions& options) {
  const double band = options.distance_threshold_m;
  if (!std::isfinite(band) || band <= 0 || options.max_iterations < 1 || options.max_fit_points < 0 ||
      !(options.probability > 0 && options.probability < 1) ||
      !std::isfinite(options.object_min_height_m) || !std::isfinite(options.max_tilt_rad) ||
      !options.expected_normal_B.allFinite() || options.expected_normal_B.norm() < 1e-9) {
    return absl::InvalidArgumentError(
        "FindTablePlane: distance_threshold_m > 0, max_iterations >= 1, max_fit_points >= 0, "
        "probability in (0, 1), "
        "finite heights and tilt, and a non-zero expected normal are required");
  }
  if (!cloud_B.allFinite() || !viewpoint_B.allFinite()) {
    return absl::InvalidArgumentError("FindTablePlane: non-finite point or viewpoint");
  }
  if (cloud_B.rows() < 3) {
    return absl::NotFoundError(
        absl::StrFormat("FindTablePlane: %d points, a plane needs 3", cloud_B.rows()));
  }

  int64_t num_fit = cloud_B.rows();
  pcl::ModelCoefficients coefficients;
  pcl::PointIndices inliers;
  try {
    pcl::SACSegmentation<pcl::PointXYZ> sac;
    sac.setInputCloud(internal::ToPcl(cloud_B));
    if (options.max_fit_points > 0 && cloud_B.rows() > options.max_fit_points) {
      const int64_t stride = (cloud_B.rows() + options.max_fit_points - 1) / options.max_fit_points;
      auto subset = pcl::make_shared<pcl::Indices>();
      for (int64_t i = 0; i < cloud_B.rows(); i += stride) subset->push_back(int(i));
      sac.setIndices(subset);
      num_fit = int64_t(subset->size());
    }
    if (options.max_tilt_rad > 0) {
      // PERPENDICULAR_PLANE: a plane perpendicular to the axis, i.e. with its
      // normal within eps of it.
      sac.setModelType(pcl::SACMODEL_PERPENDICULAR_PLANE);
      sac.setAxis(options.expected_normal_B.normalized().cast<float>());
      sac.setEpsAngle(options.max_tilt_rad);
    } else {
      sac.setModelType(pcl::SACMODEL_PLANE);
    }
    sac.setMethodType(pcl::SAC_RANSAC);
    sac.setDistanceThreshold(band);
    sac.setMaxIterations(options.max_iterations);
    sac.setProbability(options.probability);
    sac.setOptimizeCoefficients(options.refine);
    // One thread: PCL's RANSAC is seeded (12345) and then deterministic.
    sac.setNumberOfThreads(1);
    sac.segment(inliers, coefficients);
  } catch (const std::exception& e) {
    return absl::InternalError(std::string("FindTablePlane: PCL: ") + e.what());
  }
  if (inliers.indices.empty() || coefficients.values.size() != 4) {
    return absl::NotFoundError(absl::StrFormat(
        "FindTablePlane: no plane within %g rad of the expected normal among %d points",
        options.max_tilt_rad, cloud_B.rows()));
  }

  TablePlaneResult result;
  result.num_input = cloud_B.rows();
  result.num_fit_points = num_fit;
  result.num_ransac_inliers = int64_t(inliers.indices.size());
  Vec3 n(coefficients.values[0], coefficients.values[1], coefficients.values[2]);
  double d = coefficients.values[3];
  const double norm = n.norm();
  if (!(norm > 0) || !std::isfinite(d)) return absl::InternalError("FindTablePlane: bad plane");
  n /= norm;
  d /= norm;
  if (n.dot(viewpoint_B) + d < 0) {  // orient towards the camera
    n = -n;
    d = -d;
  }
  result.table_B.normal_B = n;
  result.table_B.offset_m = d;

  const double top = options.object_min_height_m > 0 ? options.object_min_height_m : band;
  for (int64_t i = 0; i < cloud_B.rows(); ++i) {
    const double h = result.table_B.SignedDistance(cloud_B.row(i).transpose().cast<double>());
    if (h < -band) {
      result.below_index.push_back(int32_t(i));
    } else if (h <= top) {
      result.table_index.push_back(int32_t(i));
    } else {
      result.above_index.push_back(int32_t(i));
    }
  }
  result.above_B = SelectRows(cloud_B, result.above_index);
  return result;
}

}  // namespace scn::perception
