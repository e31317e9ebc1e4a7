#include "core/model/inputs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "core/common/random.h"
#include "core/world/synthetic.h"
#include "tests/model/test_util.h"

namespace scn {
namespace {

std::vector<float> RandomCloud(int n, uint64_t seed, double scale) {
  Rng rng(seed);
  std::vector<float> xyz(3 * n);
  for (auto& v : xyz) v = static_cast<float>(rng.Uniform(-scale, scale));
  return xyz;
}

float D2(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// Brute force FPS: recompute every point's distance to the whole chosen set.
std::vector<int32_t> BruteForceFps(const std::vector<float>& xyz, int m) {
  const int n = static_cast<int>(xyz.size() / 3);
  std::vector<int32_t> chosen{0};
  while (static_cast<int>(chosen.size()) < m) {
    int best = 0;
    float best_d = -1;
    for (int i = 0; i < n; ++i) {
      float d = std::numeric_limits<float>::infinity();
      for (int c : chosen) d = std::min(d, D2(&xyz[3 * i], &xyz[3 * c]));
      if (d > best_d) {
        best_d = d;
        best = i;
      }
    }
    chosen.push_back(best);
  }
  return chosen;
}

TEST(FarthestPointSampleTest, EqualsBruteForce) {
  for (uint64_t seed : {1, 2, 3}) {
    auto xyz = RandomCloud(300, seed, 0.1);
    // Duplicates make ties.
    for (int k = 0; k < 3; ++k) xyz[30 + k] = xyz[60 + k];
    const auto fast = FarthestPointSample(xyz.data(), 300, 64);
    EXPECT_EQ(fast, BruteForceFps(xyz, 64)) << seed;
    // Distinct while the cloud has distinct points left.
    std::vector<int32_t> sorted = fast;
    std::sort(sorted.begin(), sorted.end());
    EXPECT_EQ(std::unique(sorted.begin(), sorted.end()), sorted.end());
  }
  const float line[] = {0, 0, 0, 1, 0, 0, 0.4f, 0, 0, 0.6f, 0, 0};
  EXPECT_EQ(FarthestPointSample(line, 4, 3), (std::vector<int32_t>{0, 1, 2}));
}

TEST(BallQueryTest, EqualsBruteForce) {
  const auto pts = RandomCloud(500, 9, 0.1);
  const auto centres = RandomCloud(40, 10, 0.1);
  const float radius = 0.04f;
  const int k = 16;
  std::vector<int32_t> out(40 * k), hits_out(40);
  BallQuery(pts.data(), 500, centres.data(), 40, radius, k, out.data(), hits_out.data());
  int short_balls = 0;
  for (int c = 0; c < 40; ++c) {
    std::vector<int32_t> hits;
    for (int i = 0; i < 500; ++i) {
      if (D2(&pts[3 * i], &centres[3 * c]) < radius * radius) hits.push_back(i);
    }
    std::vector<int32_t> want;
    if (hits.empty()) {
      int nearest = 0;
      for (int i = 1; i < 500; ++i) {
        if (D2(&pts[3 * i], &centres[3 * c]) < D2(&pts[3 * nearest], &centres[3 * c])) nearest = i;
      }
      want.assign(k, nearest);
    } else {
      for (int j = 0; j < k; ++j)
        want.push_back(j < static_cast<int>(hits.size()) ? hits[j] : hits[0]);
    }
    short_balls += hits.size() < static_cast<size_t>(k);
    EXPECT_EQ(std::vector<int32_t>(out.begin() + c * k, out.begin() + (c + 1) * k), want) << c;
    // The distinct leading entries: every hit up to k, or the one nearest.
    EXPECT_EQ(hits_out[c], std::clamp<int>(static_cast<int>(hits.size()), 1, k)) << c;
  }
  EXPECT_GT(short_balls, 0);  // the padding rule was exercised
}

TEST(PrepareSceneTest, VoxelIndexAndRelativeCoordinates) {
  const ModelConfig c;  // paper volume
  PointCloud cloud(5, 3);
  cloud << -0.49f, -0.79f, -0.05f,  // near the lower corner: voxel 0
      0.49f, 0.79f, 0.29f,          // last voxel
      0.0f, 0.0f, 0.0f,             // centre
      0.6f, 0.0f, 0.0f,             // outside (x)
      0.0f, 0.0f, 0.30f;            // on the upper face: outside
  const SceneInput in = PrepareScene(c, cloud);
  ASSERT_EQ(in.size(), 3);
  EXPECT_EQ(in.voxel[0], 0);
  EXPECT_EQ(in.voxel[1], 7 * 64 + 15 * 4 + 3);
  // (0, 0, 0): i = (4, 8, 0) -> centre (0.0625, 0.05, -0.015).
  EXPECT_EQ(in.voxel[2], 4 * 64 + 8 * 4 + 0);
  EXPECT_NEAR(in.rel[6], -0.0625, 1e-6);
  EXPECT_NEAR(in.rel[7], -0.05, 1e-6);
  EXPECT_NEAR(in.rel[8], 0.015, 1e-6);
  // (-0.49, -0.79, -0.05) - centre (-0.4375, -0.75, -0.015).
  EXPECT_NEAR(in.rel[0], -0.0525, 1e-6);
  EXPECT_NEAR(in.rel[1], -0.04, 1e-6);
  EXPECT_NEAR(in.rel[2], -0.035, 1e-6);
  // Capped at scene_points, evenly strided.
  ModelConfig small = c;
  small.scene_points = 100;
  const PairSample p = MakeSyntheticPair(3);
  EXPECT_EQ(PrepareScene(small, p.scene_cloud_M).size(), 100);
}

TEST(PrepareObjectTest, ShapesAndGrouping) {
  const ModelConfig c = testing::TinyConfig();
  SyntheticPairOptions so;
  so.object_points = 300;  // resampled to 256
  const PairSample p = MakeSyntheticPair(4, so);
  auto in = PrepareObject(c, p.object_cloud_Q);
  ASSERT_TRUE(in.ok()) << in.status();
  const int s1 = c.sa1.centroids, k1 = c.sa1.neighbours, s2 = c.sa2.centroids,
            k2 = c.sa2.neighbours;
  EXPECT_EQ(in->g1.size(), static_cast<size_t>(s1 * k1 * 3));
  EXPECT_EQ(in->c1.size(), static_cast<size_t>(s1 * 3));
  EXPECT_EQ(in->g2.size(), static_cast<size_t>(s2 * k2 * 3));
  EXPECT_EQ(in->idx2.size(), static_cast<size_t>(s2 * k2));
  EXPECT_EQ(in->c2.size(), static_cast<size_t>(s2 * 3));
  // Grouped offsets lie inside the ball; the first neighbour of a centroid
  // of SA1 is a real hit.
  for (size_t i = 0; i < in->g1.size(); i += 3) {
    const double r2 =
        in->g1[i] * in->g1[i] + in->g1[i + 1] * in->g1[i + 1] + in->g1[i + 2] * in->g1[i + 2];
    EXPECT_LT(r2, c.sa1.radius * c.sa1.radius + 1e-9);
  }
  for (int32_t v : in->idx2) {
    EXPECT_GE(v, 0);
    EXPECT_LT(v, s1);
  }
  PointCloud empty(0, 3);
  EXPECT_TRUE(absl::IsInvalidArgument(PrepareObject(c, empty).status()));
  PointCloud bad = p.object_cloud_Q;
  bad(0, 0) = std::numeric_limits<float>::quiet_NaN();
  EXPECT_TRUE(absl::IsInvalidArgument(PrepareObject(c, bad).status()));
}

}  // namespace
}  // namespace scn
