#include "core/perception/clustering.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <map>

#include "core/common/random.h"
#include "core/perception/perceive.h"
#include "tests/perception/test_frames.h"

namespace scn::perception {
namespace {

// n points uniform in a cube of side `side` at `center`.
void AddBlob(const Vec3& center, double side, int n, Rng& rng, std::vector<Vec3>* out) {
  for (int i = 0; i < n; ++i) {
    out->push_back(center + side * Vec3(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.5, 0.5),
                                        rng.Uniform(-0.5, 0.5)));
  }
}

PointCloud ToCloud(const std::vector<Vec3>& p) {
  PointCloud c(int64_t(p.size()), 3);
  for (size_t i = 0; i < p.size(); ++i) c.row(int64_t(i)) = p[i].cast<float>().transpose();
  return c;
}

// Dense blobs 5 cm apart are separate objects; a small one is noise.
TEST(ClusteringTest, SeparatesBlobsAndDropsSmallOnes) {
  Rng rng(5);
  std::vector<Vec3> p;
  AddBlob(Vec3(0.5, 0.0, 0.05), 0.05, 1500, rng, &p);
  AddBlob(Vec3(0.5, 0.1, 0.05), 0.04, 1000, rng, &p);  // 5.5 cm gap
  AddBlob(Vec3(0.8, 0.3, 0.02), 0.01, 20, rng, &p);    // below min_points
  absl::StatusOr<ClusterResult> r = ExtractClusters(ToCloud(p));
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->clusters.size(), 2u);
  EXPECT_EQ(r->clusters[0].index.size(), 1500u);  // largest first
  EXPECT_EQ(r->clusters[1].index.size(), 1000u);
  EXPECT_LT((r->clusters[0].centroid_B - Vec3(0.5, 0.0, 0.05)).norm(), 0.003);
  EXPECT_LT((r->clusters[1].centroid_B - Vec3(0.5, 0.1, 0.05)).norm(), 0.003);
  EXPECT_EQ(r->unclustered_index.size(), 20u);
  EXPECT_TRUE(r->clusters[1].bounds_B.Contains(Vec3(0.5, 0.1, 0.05)));

  ClusterOptions coarse;
  coarse.tolerance_m = 0.06;  // wider than the gap: one object
  r = ExtractClusters(ToCloud(p), coarse);
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r->clusters.size(), 1u);
  ClusterOptions capped;
  capped.max_points = 1200;  // the large blob is too large to be an object
  r = ExtractClusters(ToCloud(p), capped);
  ASSERT_TRUE(r.ok());
  ASSERT_EQ(r->clusters.size(), 1u);
  EXPECT_EQ(r->clusters[0].index.size(), 1000u);
}

// On the rendered frame: one cluster per object, centred on that object's
// visible points, made of that object's pixels only.
void ExpectClustersMatchObjects(const TabletopFrame& f, const PerceptionOptions& options,
                                const char* name) {
  absl::StatusOr<PerceptionResult> r = Perceive(f.frame, testing::BuiltInLinks(), options);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->clusters.size(), f.objects.size()) << name;
  const double cut = options.table.distance_threshold_m;
  std::vector<bool> used(r->clusters.size(), false);
  for (size_t o = 0; o < f.objects.size(); ++o) {
    const Vec3 truth_B = testing::SegmentCentroid_B(f, f.object_segment[o], cut);
    size_t best = 0;
    double best_d = INFINITY;
    for (size_t c = 0; c < r->clusters.size(); ++c) {
      const double d = (r->clusters[c].centroid_B - truth_B).norm();
      if (d < best_d) {
        best_d = d;
        best = c;
      }
    }
    std::printf("%s: object %zu (%s) -> cluster %zu, %zu points, centroid off by %.2f mm\n", name,
                o, f.objects[o]->name.c_str(), best, r->clusters[best].index.size(),
                1000 * best_d);
    EXPECT_LT(best_d, 0.01) << name << " object " << o;
    EXPECT_FALSE(used[best]) << name << ": two objects on one cluster";
    used[best] = true;
    // Purity: the cluster's pixels are this object's.
    int64_t own = 0, total = 0;
    for (size_t p = 0; p < r->pixel_label.size(); ++p) {
      if (r->pixel_label[p] != int32_t(best)) continue;
      ++total;
      own += f.rendered.segment[p] == f.object_segment[o] ? 1 : 0;
    }
    EXPECT_GE(double(own), 0.99 * double(total)) << name << " object " << o;
  }
}

TEST(ClusteringTest, ClustersMatchTheObjects) {
  PerceptionOptions o;
  o.select_target = false;
  ExpectClustersMatchObjects(testing::CleanFrame(), o, "noise-free");
}

TEST(ClusteringTest, ClustersMatchTheObjectsWithDepthNoise) {
  PerceptionOptions o;
  o.select_target = false;
  o.table.distance_threshold_m = 0.02;
  o.clusters.min_points = 150;
  ExpectClustersMatchObjects(testing::NoisyFrame(), o, "noisy");
}

TEST(ClusteringTest, BadOptionsAndEmptyInput) {
  ClusterOptions o;
  o.tolerance_m = 0;
  PointCloud cloud(1, 3);
  cloud.setZero();
  EXPECT_EQ(ExtractClusters(cloud, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = ClusterOptions();
  o.max_points = o.min_points - 1;
  EXPECT_EQ(ExtractClusters(cloud, o).status().code(), absl::StatusCode::kInvalidArgument);
  absl::StatusOr<ClusterResult> r = ExtractClusters(PointCloud(0, 3));
  ASSERT_TRUE(r.ok());
  EXPECT_TRUE(r->clusters.empty());
}

}  // namespace
}  // namespace scn::perception
