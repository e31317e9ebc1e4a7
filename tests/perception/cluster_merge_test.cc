// Stacked clusters merge, side-by-side ones do not.
#include "core/perception/cluster_merge.h"

#include <gtest/gtest.h>

#include <vector>

namespace scn::perception {
namespace {

void AddDisk(std::vector<Vec3>* p, double cx, double cy, double r, double z0, double z1) {
  for (double z = z0; z <= z1 + 1e-9; z += 0.004)
    for (double x = cx - r; x <= cx + r + 1e-9; x += 0.004)
      for (double y = cy - r; y <= cy + r + 1e-9; y += 0.004)
        if ((x - cx) * (x - cx) + (y - cy) * (y - cy) <= r * r) p->emplace_back(x, y, z);
}

PointCloud ToCloud(const std::vector<Vec3>& p) {
  PointCloud c(p.size(), 3);
  for (size_t i = 0; i < p.size(); ++i) c.row(i) = p[i].cast<float>().transpose();
  return c;
}

TEST(ClusterMergeTest, ANeckAboveItsBodyJoinsIt) {
  // A bottle: body r 3 cm up to 12 cm, a neck r 1 cm from 14.5 cm (a gap
  // wider than the 1 cm tolerance); beside it, 10 cm away, a box.
  std::vector<Vec3> p;
  AddDisk(&p, 0.3, 0.0, 0.03, 0.01, 0.12);
  AddDisk(&p, 0.3, 0.0, 0.01, 0.145, 0.18);
  AddDisk(&p, 0.3, 0.12, 0.025, 0.01, 0.05);
  const PointCloud cloud = ToCloud(p);
  auto clusters = ExtractClusters(cloud);
  ASSERT_TRUE(clusters.ok());
  ASSERT_EQ(clusters->clusters.size(), 3u);  // body, box, neck
  const size_t body = clusters->clusters[0].index.size(), neck = clusters->clusters[2].index.size();
  EXPECT_EQ(MergeStackedClusters(cloud, Plane{}, {}, &*clusters), 1);
  ASSERT_EQ(clusters->clusters.size(), 2u);
  EXPECT_EQ(clusters->clusters[0].index.size(), body + neck);
  EXPECT_TRUE(std::is_sorted(clusters->clusters[0].index.begin(), clusters->clusters[0].index.end()));
  EXPECT_GT(clusters->clusters[0].bounds_B.max.z(), 0.17);  // the neck's top
  EXPECT_NEAR(clusters->clusters[1].centroid_B.y(), 0.12, 1e-3);  // the box on its own

  ClusterMergeOptions off;
  off.enabled = false;
  auto again = ExtractClusters(cloud);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(MergeStackedClusters(cloud, Plane{}, off, &*again), 0);
  EXPECT_EQ(again->clusters.size(), 3u);
}

}  // namespace
}  // namespace scn::perception
