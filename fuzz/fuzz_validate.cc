// The engine's request validation (ValidateCloud, ValidatePoses in
// core/engine/collision_checker.h), which the service applies to every
// cloud and pose array it receives, on arbitrary float32 data. Accepted poses
// must be rigid: PoseFromRow12 of an accepted row preserves lengths.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <vector>

#include "core/engine/collision_checker.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  // Copied into floats so that the checks see aligned data, as the service's
  // protobuf repeated fields give them.
  std::vector<float> values(size / sizeof(float));
  if (!values.empty()) std::memcpy(values.data(), data, values.size() * sizeof(float));
  const int64_t num_points = static_cast<int64_t>(values.size() / 3);
  (void)scn::ValidateCloud(values.data(), num_points, 1 << 20, "fuzz");

  const int64_t num_poses = static_cast<int64_t>(values.size() / 12);
  if (!scn::ValidatePoses(values.data(), num_poses, num_poses).ok()) return 0;
  for (int64_t i = 0; i < num_poses; ++i) {
    const scn::Pose X = scn::PoseFromRow12(values.data() + 12 * i);
    const double length = (X.linear() * scn::Vec3(1.0, 2.0, 2.0)).norm();  // |v| = 3
    scn::fuzz::Check(std::abs(length - 3.0) < 1e-2, "an accepted pose that is not rigid");
    float row[12];
    scn::PoseToRow12(X, row);
    scn::fuzz::Check(std::memcmp(row, values.data() + 12 * i, sizeof(row)) == 0,
                     "PoseToRow12 does not invert PoseFromRow12");
  }
  return 0;
}
