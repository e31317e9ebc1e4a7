#include "core/training/pair_inputs.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/geometry/pose_rows.h"
#include "core/world/synthetic.h"
#include "tests/model/test_util.h"

namespace scn {
namespace {

TEST(PrepareQueriesTest, FeaturesAndVolume) {
  const ModelConfig c;
  PoseArray poses(4, 7);
  const double s = std::sqrt(0.5);
  poses << 0.01f, 0.02f, 0.03f, 1, 0, 0, 0,                                        // identity
      -0.49f, -0.79f, -0.05f, static_cast<float>(s), 0, 0, static_cast<float>(s),  // 90 deg about z
      0.0f, 0.0f, 0.31f, 1, 0, 0, 0,  // above the volume
      0.0f, 0.0f, 0.0f, 0, 0, 0, 0;   // invalid quaternion
  const QueryInput q = PrepareQueries(c, poses);
  ASSERT_EQ(q.size(), 2);
  EXPECT_EQ(q.in_volume, (std::vector<uint8_t>{1, 1, 0, 0}));
  EXPECT_EQ(q.index, (std::vector<int32_t>{0, 1}));
  // Pose 0: coarse j = floor(([0.01,0.02,0.03] - lower) / [0.25,0.2,0.18]) = (2, 4, 0);
  // centre = lower + (j + 0.5) * 2 voxel = (0.125, 0.1, 0.03).
  EXPECT_EQ(q.voxel[0], 2 * 16 + 4 * 2 + 0);
  EXPECT_NEAR(q.features[0], 0.01 - 0.125, 1e-6);
  EXPECT_NEAR(q.features[1], 0.02 - 0.1, 1e-6);
  EXPECT_NEAR(q.features[2], 0.0, 1e-6);
  const float identity6[] = {1, 0, 0, 0, 1, 0};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(q.features[3 + k], identity6[k], 1e-6);
  // Pose 1: Rz(90): first column (0, 1, 0), second (-1, 0, 0).
  EXPECT_EQ(q.voxel[1], 0);
  const float rz6[] = {0, 1, 0, -1, 0, 0};
  for (int k = 0; k < 6; ++k) EXPECT_NEAR(q.features[9 + 3 + k], rz6[k], 1e-6);
}

// The training inputs use every checker's volume rule: positions on and
// next to each face (the float neighbours of the bound) are in or out
// exactly as CentroidInVolume says, and an inside one always gets a valid
// coarse voxel (a quotient that rounds up to the grid size is clamped).
TEST(PrepareQueriesTest, VolumeRuleIsEveryCheckersAtTheFaces) {
  const ModelConfig c;
  const Aabb volume{c.volume_lower, c.volume_upper};
  std::vector<float> ts;
  for (int axis = 0; axis < 3; ++axis) {
    for (double bound : {c.volume_lower[axis], c.volume_upper[axis]}) {
      const float b = static_cast<float>(bound);
      for (float t : {std::nextafter(b, -1e9f), b, std::nextafter(b, 1e9f)}) {
        ts.push_back(static_cast<float>(axis));
        ts.push_back(t);
      }
    }
  }
  const int64_t n = static_cast<int64_t>(ts.size() / 2);
  PoseArray poses(n, 7);
  std::vector<float> rows(12 * n);
  for (int64_t i = 0; i < n; ++i) {
    float t[3] = {0.01f, 0.02f, 0.03f};
    t[static_cast<int>(ts[2 * i])] = ts[2 * i + 1];
    poses.row(i) << t[0], t[1], t[2], 1, 0, 0, 0;
    const float row[12] = {1, 0, 0, 0, 1, 0, 0, 0, 1, t[0], t[1], t[2]};
    std::copy(row, row + 12, &rows[12 * i]);
  }
  const QueryInput q = PrepareQueries(c, poses);
  int inside = 0;
  for (int64_t i = 0; i < n; ++i) {
    const bool want = CentroidInVolume(&rows[12 * i], Vec3::Zero(), volume);
    EXPECT_EQ(q.in_volume[i] == 1, want) << "pose " << i;
    inside += want;
  }
  EXPECT_EQ(inside, q.size());
  EXPECT_GE(inside, 6);  // the lower bounds and the floats below the upper ones
  for (int32_t v : q.voxel) {
    EXPECT_GE(v, 0);
    EXPECT_LT(v, c.NumCoarseVoxels());
  }
}

TEST(PreparePairTest, LabelsFollowInVolumeQueries) {
  const ModelConfig c = testing::TinyConfig();
  const PairSample p = MakeSyntheticPair(5);
  auto prepared = PreparePair(c, p);
  ASSERT_TRUE(prepared.ok()) << prepared.status();
  ASSERT_EQ(prepared->labels.size(), static_cast<size_t>(prepared->queries.size()));
  EXPECT_LT(prepared->queries.size(), p.poses.rows());  // some poses are outside
  for (int64_t i = 0; i < prepared->queries.size(); ++i) {
    EXPECT_EQ(prepared->labels[i], p.labels[prepared->queries.index[i]] ? 1.0f : 0.0f);
  }
  PairSample broken = p;
  broken.labels.pop_back();
  EXPECT_TRUE(absl::IsInvalidArgument(PreparePair(c, broken).status()));
}

}  // namespace
}  // namespace scn
