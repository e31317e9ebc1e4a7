#include "core/geometry/distance_bound_grid.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <random>
#include <vector>

namespace scn {
namespace {

Aabb Box() {
  Aabb b;
  b.min = Vec3(-0.5, -0.8, -0.06);
  b.max = Vec3(0.5, 0.8, 0.3);
  return b;
}

double NearestDistance(const std::vector<float>& pts, const Vec3& x) {
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < pts.size(); i += 3)
    best = std::min(best, (Vec3(pts[i], pts[i + 1], pts[i + 2]) - x).norm());
  return best;
}

TEST(DistanceBoundGridTest, NeverExceedsTheDistanceAndStaysWithinTwoCellDiagonals) {
  std::mt19937 rng(3);
  const Aabb box = Box();
  // A few clusters (objects) and a plane (the table): the shapes it bounds.
  std::vector<float> pts;
  std::uniform_real_distribution<double> u(0, 1);
  for (int c = 0; c < 4; ++c) {
    const Vec3 centre(u(rng) - 0.5, 1.4 * u(rng) - 0.7, 0.05 + 0.1 * u(rng));
    for (int i = 0; i < 300; ++i) {
      const Vec3 p = centre + 0.04 * Vec3(u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5);
      pts.insert(pts.end(), {float(p.x()), float(p.y()), float(p.z())});
    }
  }
  for (int i = 0; i < 2000; ++i)
    pts.insert(pts.end(), {float(u(rng) - 0.5), float(1.6 * u(rng) - 0.8), 0.0f});
  const double cell = 0.02, unit = 0.01;
  auto grid = DistanceBoundGrid::Build(pts.data(), pts.size() / 3, box, cell, unit);
  ASSERT_TRUE(grid.ok()) << grid.status();
  EXPECT_GT(grid->occupied_cells(), 100);
  double worst_gap = 0;
  for (int q = 0; q < 3000; ++q) {
    const Vec3 x(box.min.x() + u(rng) * box.extent().x(), box.min.y() + u(rng) * box.extent().y(),
                 box.min.z() + u(rng) * box.extent().z());
    const double d = NearestDistance(pts, x);
    const double b = grid->LowerBound(x);
    ASSERT_LE(b, d + 1e-12) << "at " << x.transpose();
    worst_gap = std::max(worst_gap, d - b);
  }
  // Loose only by the two cells' extents and the storage unit.
  EXPECT_LE(worst_gap, 2 * std::sqrt(3.0) * cell + unit + 1e-9);
}

TEST(DistanceBoundGridTest, EmptyCloudBoundsByTheLargestValueAndOutsideIsZero) {
  auto grid = DistanceBoundGrid::Build(nullptr, 0, Box(), 0.02);
  ASSERT_TRUE(grid.ok());
  EXPECT_DOUBLE_EQ(grid->LowerBound(Vec3(0, 0, 0.1)), grid->max_distance());
  EXPECT_EQ(grid->LowerBound(Vec3(2, 0, 0.1)), 0.0);
  // Points outside the box and non-finite ones are not part of the cloud.
  const float nan = std::numeric_limits<float>::quiet_NaN();
  const std::vector<float> outside = {3, 0, 0, nan, 0, 0};
  auto g2 = DistanceBoundGrid::Build(outside.data(), 2, Box(), 0.02);
  ASSERT_TRUE(g2.ok());
  EXPECT_EQ(g2->occupied_cells(), 0);
}

TEST(DistanceBoundGridTest, RefusesBadArguments) {
  const float p[3] = {0, 0, 0};
  Aabb flat = Box();
  flat.max.z() = flat.min.z();
  EXPECT_FALSE(DistanceBoundGrid::Build(p, 1, flat, 0.02).ok());
  EXPECT_FALSE(DistanceBoundGrid::Build(p, 1, Box(), 0.0).ok());
  EXPECT_FALSE(DistanceBoundGrid::Build(p, 1, Box(), std::nan("")).ok());
  EXPECT_FALSE(DistanceBoundGrid::Build(p, 1, Box(), 0.02, -1).ok());
  EXPECT_FALSE(DistanceBoundGrid::Build(nullptr, 5, Box(), 0.02).ok());
  EXPECT_FALSE(DistanceBoundGrid::Build(p, -1, Box(), 0.02).ok());
  EXPECT_FALSE(DistanceBoundGrid::Build(p, 1, Box(), 1e-5).ok());  // too many cells
}

}  // namespace
}  // namespace scn
