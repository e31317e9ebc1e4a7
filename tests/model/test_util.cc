#include "tests/model/test_util.h"

#include "core/world/synthetic.h"

namespace scn::testing {

ModelConfig TinyConfig() {
  ModelConfig c;
  c.name = "tiny";
  c.scene_point_mlp = {32, 64};
  c.scene_conv1 = 64;
  c.scene_conv2 = 128;
  c.sa1 = {64, 0.04, 16, {32, 64}};
  c.sa2 = {16, 0.08, 16, {64, 64}};
  c.sa3_mlp = {64, 128};
  c.object_fc = {128, 128};
  c.classifier = {128, 64};
  c.object_points = 256;
  c.scene_points = 8192;
  return c;
}

absl::StatusOr<PairSample> VectorPairSource::Next() {
  if (next_ >= pairs_.size()) return absl::OutOfRangeError("end of pairs");
  return pairs_[next_++];
}

std::vector<PairSample> SyntheticPairs(int count, uint64_t first_seed, int scene_points,
                                       int object_points, int queries) {
  std::vector<PairSample> out;
  for (int i = 0; i < count; ++i) {
    SyntheticPairOptions o;
    o.scene_points = scene_points;
    o.object_points = object_points;
    o.queries = queries;
    out.push_back(MakeSyntheticPair(first_seed + i, o));
  }
  return out;
}

}  // namespace scn::testing

// The test binary's main (replaces gtest_main, which the linker then leaves
// out): set a passive OpenMP wait policy first; see core/common/openmp_env.h.
#include <gtest/gtest.h>

#include "core/common/openmp_env.h"

int main(int argc, char** argv) {
  scn::EnsurePassiveOpenMpWait();
  ::testing::InitGoogleTest(&argc, argv);
  return RUN_ALL_TESTS();
}
