#include "tests/engine/learned_test_util.h"

#include <unistd.h>

#include <cstdlib>
#include <filesystem>

#include "core/common/random.h"
#include "core/engine/random_model.h"
#include "core/geometry/pose.h"
#include "core/model/model_file.h"
#include "core/world/synthetic.h"

namespace scn::testing_util {

namespace fs = std::filesystem;

ModelConfig Compact() { return *ModelConfigPreset("compact"); }

// A compact random-weight model (calibrated: probabilities spread around the
// default threshold, see random_model.h) saved to a temporary file, once.
const std::string& CompactModelPath() {
  static const std::string path = [] {
    const fs::path p =
        fs::temp_directory_path() / ("scn_engine_test_" + std::to_string(::getpid()) + ".scnmodel");
    auto file = CalibratedRandomModel(Compact(), 7);
    if (!file.ok()) std::abort();
    const absl::Status st = WriteModelFile(p.string(), *file);
    if (!st.ok()) std::abort();
    return p.string();
  }();
  return path;
}

PairSample Pair(uint64_t seed, int scene_points, int object_points) {
  SyntheticPairOptions o;
  o.scene_points = scene_points;    // below config.scene_points: no subsampling
  o.object_points = object_points;  // exactly config.object_points: used as given
  o.queries = 0;
  o.boxes = 5;
  return MakeSyntheticPair(seed, o);
}

// n random poses X_MO: translations over the volume plus a 5 cm margin (so
// some are outside), uniform rotations.
std::vector<float> RandomPoses(int64_t n, uint64_t seed, double margin) {
  Rng rng(seed);
  std::vector<float> poses(n * 12);
  for (int64_t i = 0; i < n; ++i) {
    const Mat3 R = RandomRotation(rng);
    const Vec3 t(rng.Uniform(-0.5 - margin, 0.5 + margin), rng.Uniform(-0.8 - margin, 0.8 + margin),
                 rng.Uniform(-0.06 - margin, 0.30 + margin));
    PoseToRow12(MakePose(R, t), &poses[i * 12]);
  }
  return poses;
}

}  // namespace scn::testing_util
