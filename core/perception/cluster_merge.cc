#include "core/perception/cluster_merge.h"

#include <algorithm>
#include <limits>

#include "core/geometry/polygon2d.h"

namespace scn::perception {
namespace {

// Coordinates in the table plane (any orthonormal pair orthogonal to n).
struct PlaneAxes {
  Vec3 u, v;
  explicit PlaneAxes(const Vec3& n) {
    u = (std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized();
    v = n.cross(u);
  }
  Eigen::Vector2d Of(const Vec3& p) const { return {u.dot(p), v.dot(p)}; }
};

void Refresh(const PointCloud& cloud_B, Cluster* c) {
  std::sort(c->index.begin(), c->index.end());
  Vec3 sum = Vec3::Zero();
  c->bounds_B.min = Vec3::Constant(std::numeric_limits<double>::infinity());
  c->bounds_B.max = -c->bounds_B.min;
  for (int32_t i : c->index) {
    const Vec3 p = cloud_B.row(i).transpose().cast<double>();
    sum += p;
    c->bounds_B.min = c->bounds_B.min.cwiseMin(p);
    c->bounds_B.max = c->bounds_B.max.cwiseMax(p);
  }
  c->centroid_B = sum / double(std::max<size_t>(1, c->index.size()));
}

}  // namespace

int MergeStackedClusters(const PointCloud& cloud_B, const Plane& table_B,
                         const ClusterMergeOptions& options, ClusterResult* result) {
  if (!options.enabled || result == nullptr || result->clusters.size() < 2) return 0;
  const PlaneAxes axes(table_B.normal_B.normalized());
  auto footprint = [&](const Cluster& c) {
    std::vector<Eigen::Vector2d> flat;
    flat.reserve(c.index.size());
    for (int32_t i : c.index) flat.push_back(axes.Of(cloud_B.row(i).transpose().cast<double>()));
    return ConvexHull2d(std::move(flat));
  };
  std::vector<Cluster>& cs = result->clusters;  // largest first
  int merges = 0;
  // Smallest first, each into the largest cluster it overlaps enough.
  for (int j = static_cast<int>(cs.size()) - 1; j > 0; --j) {
    for (int i = 0; i < j; ++i) {
      const Polygon2d hull = footprint(cs[i]);
      if (hull.size() < 3) continue;
      size_t inside = 0;
      for (int32_t k : cs[j].index)
        inside += InsideConvex(hull, axes.Of(cloud_B.row(k).transpose().cast<double>())) ? 1 : 0;
      if (inside < options.min_overlap * static_cast<double>(cs[j].index.size())) continue;
      cs[i].index.insert(cs[i].index.end(), cs[j].index.begin(), cs[j].index.end());
      Refresh(cloud_B, &cs[i]);
      cs.erase(cs.begin() + j);
      ++merges;
      break;
    }
  }
  std::sort(cs.begin(), cs.end(), [](const Cluster& a, const Cluster& b) {
    if (a.index.size() != b.index.size()) return a.index.size() > b.index.size();
    return a.index.front() < b.index.front();
  });
  return merges;
}

}  // namespace scn::perception
