#include "core/world/query_object.h"

#include <utility>

#include "core/geometry/pose.h"

namespace scn {

QueryObject CentreOnCloud(const PointCloud& cloud_L, const TriangleMesh& mesh_L,
                          ShapeCategory category, std::string name) {
  QueryObject q;
  const Eigen::RowVector3f c =
      cloud_L.rows() > 0 ? Eigen::RowVector3f(cloud_L.colwise().mean()) : Eigen::RowVector3f::Zero();
  q.cloud_Q = cloud_L.rowwise() - c;
  Pose X_QL = Pose::Identity();
  X_QL.translation() = -c.transpose().cast<double>();
  q.mesh_Q = TransformMesh(X_QL, mesh_L);
  q.category = category;
  q.name = std::move(name);
  return q;
}

}  // namespace scn
