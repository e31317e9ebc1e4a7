#include "core/baselines/point_field.h"

#include <gtest/gtest.h>

#include <cmath>
#include <set>

#include "core/common/random.h"

namespace scn::baselines {
namespace {

PointFieldOptions Options(bool fill) {
  PointFieldOptions o;
  o.pitch = 0.01;
  o.radius = 0.01;
  o.fill_below = fill;
  return o;
}

TEST(PointFieldTest, DistanceMinusRadiusInTheBandClampedOutside) {
  PointCloud cloud(1, 3);
  cloud << 0.003f, -0.002f, 0.001f;
  const PointFieldOptions o = Options(false);
  auto g = BuildPointField(cloud, o);
  ASSERT_TRUE(g.ok()) << g.status();
  const Vec3 p = cloud.row(0).cast<double>().transpose();
  const double band = EffectiveBand(o);
  EXPECT_DOUBLE_EQ(band, 0.03);
  for (int k = 0; k < g->dims.z(); ++k)
    for (int j = 0; j < g->dims.y(); ++j)
      for (int i = 0; i < g->dims.x(); ++i) {
        const double d = (g->Node(i, j, k) - p).norm();
        EXPECT_NEAR(g->at(i, j, k), std::min(d, band) - o.radius, 1e-6);
      }
  // Padded by radius + pitch: every boundary node is outside.
  EXPECT_GT(g->at(0, 0, 0), 0.f);
  EXPECT_GT(g->at(g->dims.x() - 1, g->dims.y() - 1, g->dims.z() - 1), 0.f);
  EXPECT_LE(g->origin.x(), p.x() - (o.radius + o.pitch));
  EXPECT_GE(g->bounds().max.x(), p.x() + (o.radius + o.pitch));
}

TEST(PointFieldTest, SampleIsTrilinearAndLargeOutside) {
  ScalarGrid g;
  g.pitch = 0.5;
  g.origin = Vec3(1, 2, 3);
  g.dims = Eigen::Vector3i(2, 3, 2);
  g.values.resize(g.num_nodes());
  // A linear function is reproduced exactly by trilinear interpolation.
  for (int k = 0; k < 2; ++k)
    for (int j = 0; j < 3; ++j)
      for (int i = 0; i < 2; ++i) {
        const Vec3 x = g.Node(i, j, k);
        g.values[g.Index(i, j, k)] = static_cast<float>(x.x() - 2 * x.y() + 3 * x.z());
      }
  const Vec3 q(1.2, 2.7, 3.1);
  EXPECT_NEAR(g.Sample(q), q.x() - 2 * q.y() + 3 * q.z(), 1e-5);
  EXPECT_NEAR(g.Sample(1.2f, 2.7f, 3.1f), q.x() - 2 * q.y() + 3 * q.z(), 1e-4);
  EXPECT_EQ(g.Sample(Vec3(0.9, 2.5, 3.2)), ScalarGrid::kOutside);
  EXPECT_EQ(g.Sample(Vec3(1.2, 3.0, 3.2)), ScalarGrid::kOutside);  // last node layer
  EXPECT_EQ(g.Sample(Vec3(NAN, 2.5, 3.2)), ScalarGrid::kOutside);
}

TEST(PointFieldTest, FillBelowMakesTheSpaceUnderASurfaceSolid) {
  // A horizontal 20 x 20 cm patch at z = 0.1; bounds reach down to z = 0.
  PointCloud cloud(41 * 41, 3);
  for (int i = 0; i < 41; ++i)
    for (int j = 0; j < 41; ++j)
      cloud.row(i * 41 + j) << -0.1f + 0.005f * i, -0.1f + 0.005f * j, 0.1f;
  Aabb bounds{Vec3(-0.1, -0.1, 0.0), Vec3(0.1, 0.1, 0.1)};
  auto open = BuildPointField(cloud, bounds, Options(false));
  auto filled = BuildPointField(cloud, bounds, Options(true));
  ASSERT_TRUE(open.ok() && filled.ok());
  const Vec3 under(0.0, 0.0, 0.04), over(0.0, 0.0, 0.14), side(0.15, 0.0, 0.04);
  EXPECT_GT(open->Sample(under), 0.f);
  EXPECT_LT(filled->Sample(under), 0.f);
  EXPECT_GT(filled->Sample(over), 0.f);
  EXPECT_EQ(filled->Sample(side), open->Sample(side));
  // The lowest layer stays outside, so the solid's level set is closed.
  for (int j = 0; j < filled->dims.y(); ++j)
    for (int i = 0; i < filled->dims.x(); ++i) EXPECT_GT(filled->at(i, j, 0), 0.f);
}

TEST(PointFieldTest, RejectsBadOptionsAndHugeGrids) {
  PointCloud cloud(2, 3);
  cloud << 0, 0, 0, 1, 1, 1;
  PointFieldOptions o = Options(true);
  o.pitch = 0;
  EXPECT_EQ(BuildPointField(cloud, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = Options(true);
  o.band = 0.012;  // below radius + sqrt(3) pitch
  EXPECT_EQ(BuildPointField(cloud, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = Options(true);
  o.max_nodes = 1000;
  EXPECT_EQ(BuildPointField(cloud, o).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(BuildPointField(PointCloud(0, 3), Options(true)).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(OccupancyGridTest, MarksExactlyTheRoundedNodes) {
  Rng rng(5);
  PointCloud cloud(300, 3);
  for (int s = 0; s < cloud.rows(); ++s)
    cloud.row(s) << rng.Uniform(-0.1, 0.07), rng.Uniform(0.2, 0.33), rng.Uniform(-0.02, 0.05);
  OccupancyGridOptions o;
  o.pitch = 0.01;
  auto g = BuildOccupancyGrid(cloud, o);
  ASSERT_TRUE(g.ok()) << g.status();
  const Vec3 lo = cloud.colwise().minCoeff().transpose().cast<double>();
  const Vec3 hi = cloud.colwise().maxCoeff().transpose().cast<double>();
  // One empty layer on every side of the rounded indices.
  EXPECT_DOUBLE_EQ(g->pitch, 0.01);
  EXPECT_TRUE(g->origin.isApprox(lo - Vec3::Constant(0.01), 1e-12));
  for (int a = 0; a < 3; ++a)
    EXPECT_EQ(g->dims[a], static_cast<int>(std::round((hi[a] - lo[a]) / 0.01)) + 3) << a;
  std::set<int64_t> marked;
  for (int s = 0; s < cloud.rows(); ++s) {
    int idx[3];
    for (int a = 0; a < 3; ++a) idx[a] = static_cast<int>(std::round((cloud(s, a) - lo[a]) / 0.01));
    marked.insert(g->Index(idx[0] + 1, idx[1] + 1, idx[2] + 1));
  }
  EXPECT_GT(marked.size(), 100u);
  for (int k = 0; k < g->dims.z(); ++k)
    for (int j = 0; j < g->dims.y(); ++j)
      for (int i = 0; i < g->dims.x(); ++i) {
        const int64_t index = g->Index(i, j, k);
        EXPECT_EQ(g->values[index], marked.count(index) ? kOccupied : kEmpty)
            << i << " " << j << " " << k;
        const bool boundary = i == 0 || j == 0 || k == 0 || i == g->dims.x() - 1 ||
                              j == g->dims.y() - 1 || k == g->dims.z() - 1;
        if (boundary) {
          EXPECT_EQ(g->values[index], kEmpty);
        }
      }
  // A point lies within half a pitch (per axis) of its node, which is inside.
  for (int s = 0; s < cloud.rows(); ++s) {
    const Vec3 p = cloud.row(s).cast<double>().transpose();
    EXPECT_LT(g->Sample(p), 0.5f);
  }
}

TEST(OccupancyGridTest, OnePointIsOneNodeInAPaddedGrid) {
  PointCloud cloud(1, 3);
  cloud << 0.3f, -0.2f, 0.1f;
  auto g = BuildOccupancyGrid(cloud, OccupancyGridOptions());
  ASSERT_TRUE(g.ok()) << g.status();
  EXPECT_EQ(g->dims, Eigen::Vector3i(3, 3, 3));
  for (int64_t i = 0; i < g->num_nodes(); ++i)
    EXPECT_EQ(g->values[i], i == g->Index(1, 1, 1) ? kOccupied : kEmpty);
  EXPECT_TRUE(g->Node(1, 1, 1).isApprox(cloud.row(0).cast<double>().transpose(), 1e-12));
}

TEST(OccupancyGridTest, RejectsBadInputAndHugeGrids) {
  PointCloud cloud(2, 3);
  cloud << 0, 0, 0, 1, 1, 1;
  OccupancyGridOptions o;
  o.pitch = 0;
  EXPECT_EQ(BuildOccupancyGrid(cloud, o).status().code(), absl::StatusCode::kInvalidArgument);
  o.pitch = NAN;
  EXPECT_EQ(BuildOccupancyGrid(cloud, o).status().code(), absl::StatusCode::kInvalidArgument);
  o = OccupancyGridOptions();
  o.max_nodes = 0;
  EXPECT_EQ(BuildOccupancyGrid(cloud, o).status().code(), absl::StatusCode::kInvalidArgument);
  o.max_nodes = 1000;  // 103^3 nodes needed
  EXPECT_EQ(BuildOccupancyGrid(cloud, o).status().code(), absl::StatusCode::kResourceExhausted);
  EXPECT_EQ(BuildOccupancyGrid(PointCloud(0, 3), OccupancyGridOptions()).status().code(),
            absl::StatusCode::kInvalidArgument);
  cloud(1, 2) = INFINITY;
  EXPECT_EQ(BuildOccupancyGrid(cloud, OccupancyGridOptions()).status().code(),
            absl::StatusCode::kInvalidArgument);
  cloud(1, 2) = NAN;
  EXPECT_EQ(BuildOccupancyGrid(cloud, OccupancyGridOptions()).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::baselines
