// Conversion of the project's clouds to PCL's, for the PCL stages' .cc files
// only (a private header: PCL types never reach the public interface).
#pragma once

#include <pcl/point_cloud.h>
#include <pcl/point_types.h>

#include "core/geometry/types.h"

namespace scn::perception::internal {

inline pcl::PointCloud<pcl::PointXYZ>::Ptr ToPcl(const PointCloud& cloud) {
  auto out = pcl::make_shared<pcl::PointCloud<pcl::PointXYZ>>();
  out->resize(size_t(cloud.rows()));
  for (int64_t i = 0; i < cloud.rows(); ++i) {
    (*out)[size_t(i)] = pcl::PointXYZ(cloud(i, 0), cloud(i, 1), cloud(i, 2));
  }
  out->width = uint32_t(cloud.rows());
  out->height = 1;
  out->is_dense = true;
  return out;
}

}  // namespace scn::perception::internal
