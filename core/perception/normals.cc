#include "core/perception/normals.h"

#include <pcl/features/normal_3d.h>
#include <pcl/search/kdtree.h>

#include <cmath>
#include <exception>
#include <string>
#include <vector>

#include <Eigen/Eigenvalues>

#include "core/common/status.h"
#include "core/perception/pcl_cloud.h"

namespace scn::perception {

namespace {

// PCL's normals at one neighbourhood (radius, or k when k > 0), facing the
// viewpoint, with the fallback for points without enough neighbours.
absl::StatusOr<NormalResult> PclNormals(const PointCloud& cloud_B, const Vec3& viewpoint_B,
                                        double radius_m, int k);

// One refinement pass (NormalOptions::refine_passes): each point's normal
// refitted over its neighbours within radius_m whose normal agrees with its
// own within the angle.
PointCloud RefineOnce(const PointCloud& cloud_B, const PointCloud& normals_B,
                      const Vec3& viewpoint_B, const pcl::search::KdTree<pcl::PointXYZ>& tree,
                      double radius_m, double cos_angle) {
  PointCloud out = normals_B;
  std::vector<int> near;
  std::vector<float> d2;
  for (int64_t i = 0; i < cloud_B.rows(); ++i) {
    const Vec3f n_i = normals_B.row(i).transpose();
    pcl::PointXYZ p(cloud_B(i, 0), cloud_B(i, 1), cloud_B(i, 2));
    if (tree.radiusSearch(p, radius_m, near, d2) < 3) continue;
    Vec3 mean = Vec3::Zero();
    int count = 0;
    for (int j : near) {
      if (normals_B.row(j).dot(n_i.transpose()) < cos_angle) continue;
      mean += cloud_B.row(j).transpose().cast<double>();
      ++count;
    }
    if (count < 3) continue;
    mean /= count;
    Mat3 cov = Mat3::Zero();
    for (int j : near) {
      if (normals_B.row(j).dot(n_i.transpose()) < cos_angle) continue;
      const Vec3 d = cloud_B.row(j).transpose().cast<double>() - mean;
      cov += d * d.transpose();
    }
    const Eigen::SelfAdjointEigenSolver<Mat3> eig(cov);
    Vec3 n = eig.eigenvectors().col(0);  // the smallest eigenvalue's
    if (n.dot(viewpoint_B - cloud_B.row(i).transpose().cast<double>()) < 0) n = -n;
    out.row(i) = n.normalized().cast<float>().transpose();
  }
  return out;
}

}  // namespace

absl::StatusOr<NormalResult> EstimateNormals(const PointCloud& cloud_B, const Vec3& viewpoint_B,
                                             const NormalOptions& options) {
  if (options.k < 0 || (options.k == 0 && !(std::isfinite(options.radius_m) &&
                                            options.radius_m > 0))) {
    return absl::InvalidArgumentError(
        "EstimateNormals: give k > 0 or a finite radius_m > 0 (k = 0)");
  }
  if (options.refine_passes < 0 || options.refine_passes > 10 ||
      (options.refine_passes > 0 &&
       !(std::isfinite(options.seed_radius_m) && options.seed_radius_m > 0 &&
         options.refine_angle_deg > 0 && options.refine_angle_deg < 90))) {
    return absl::InvalidArgumentError(
        "EstimateNormals: refine_passes in [0, 10]; with refinement a finite seed_radius_m > 0 "
        "and refine_angle_deg in (0, 90)");
  }
  if (!cloud_B.allFinite() || !viewpoint_B.allFinite()) {
    return absl::InvalidArgumentError("EstimateNormals: non-finite point or viewpoint");
  }
  if (options.refine_passes == 0 || cloud_B.rows() == 0)
    return PclNormals(cloud_B, viewpoint_B, options.radius_m, options.k);
  SCN_ASSIGN_OR_RETURN(NormalResult result,
                       PclNormals(cloud_B, viewpoint_B, options.seed_radius_m, 0));
  try {
    pcl::search::KdTree<pcl::PointXYZ> tree;
    tree.setInputCloud(internal::ToPcl(cloud_B));
    const double cos_angle = std::cos(options.refine_angle_deg * M_PI / 180);
    for (int pass = 0; pass < options.refine_passes; ++pass) {
      result.normals_B =
          RefineOnce(cloud_B, result.normals_B, viewpoint_B, tree, options.radius_m, cos_angle);
    }
  } catch (const std::exception& e) {
    return absl::InternalError(std::string("EstimateNormals: PCL: ") + e.what());
  }
  return result;
}

namespace {

absl::StatusOr<NormalResult> PclNormals(const PointCloud& cloud_B, const Vec3& viewpoint_B,
                                        double radius_m, int k) {
  NormalOptions options;
  options.radius_m = radius_m;
  options.k = k;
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

}  // namespace
}  // namespace scn::perception
