#include "core/engine/random_model.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/engine/learned_checker.h"
#include "core/geometry/pose.h"
#include "core/world/synthetic.h"

namespace scn {

absl::StatusOr<ModelFile> CalibratedRandomModel(const ModelConfig& config, uint64_t seed,
                                                double logit_std) {
  ModelFile file = RandomModelFile(config, seed);
  for (NamedTensor& t : file.tensors) {
    if (t.shape.size() < 2) continue;  // biases keep their range
    for (float& v : t.data) v *= std::sqrt(6.0f);
  }
  // Probe: logits of random in-volume poses on a few synthetic pairs.
  LearnedCheckerOptions options;
  options.threads = 1;
  SCN_ASSIGN_OR_RETURN(auto checker, LearnedChecker::FromModelFile(file, options, "random model"));
  std::vector<double> z;
  Rng rng(Rng::Mix(seed, 0xca1b));
  for (uint64_t pair_seed = 0; pair_seed < 4; ++pair_seed) {
    SyntheticPairOptions so;
    so.scene_points = 8192;
    so.object_points = config.object_points;
    so.queries = 0;
    const PairSample pair = MakeSyntheticPair(Rng::Mix(seed, pair_seed), so);
    SCN_ASSIGN_OR_RETURN(
        auto scene, checker->EncodeScene(pair.scene_cloud_M.data(), pair.scene_cloud_M.rows()));
    SCN_ASSIGN_OR_RETURN(
        auto object, checker->EncodeObject(pair.object_cloud_Q.data(), pair.object_cloud_Q.rows()));
    const int n = 1000;
    std::vector<float> poses(12 * n), p(n);
    std::vector<uint8_t> oov(n);
    for (int i = 0; i < n; ++i) {
      const Vec3 t(rng.Uniform(config.volume_lower.x(), config.volume_upper.x()),
                   rng.Uniform(config.volume_lower.y(), config.volume_upper.y()),
                   rng.Uniform(config.volume_lower.z(), config.volume_upper.z()));
      PoseToRow12(MakePose(RandomRotation(rng), t), &poses[12 * i]);
    }
    SCN_RETURN_IF_ERROR(
        checker->ScorePoses(*scene, *object, poses.data(), n, p.data(), oov.data()));
    for (int i = 0; i < n; ++i) {
      if (oov[i]) continue;
      const double q = std::clamp(static_cast<double>(p[i]), 1e-7, 1 - 1e-7);
      z.push_back(std::log(q / (1 - q)));
    }
  }
  if (z.size() < 100) return absl::InternalError("calibration: too few in-volume probes");
  std::vector<double> sorted = z;
  std::nth_element(sorted.begin(), sorted.begin() + sorted.size() / 2, sorted.end());
  const double median = sorted[sorted.size() / 2];
  double var = 0;
  for (double v : z) var += (v - median) * (v - median);
  const double sd = std::sqrt(var / z.size());
  if (!(sd > 0)) return absl::InternalError("calibration: constant logits");
  const double scale = logit_std / sd;
  const double thr = config.default_threshold;
  const double target = std::log(thr / (1 - thr));
  const std::string last = absl::StrCat("classifier.fc.", config.classifier.size());
  for (NamedTensor& t : file.tensors) {
    if (t.name == last + ".weight")
      for (float& v : t.data) v = static_cast<float>(v * scale);
    if (t.name == last + ".bias")
      t.data[0] = static_cast<float>(scale * (t.data[0] - median) + target);
  }
  file.metadata_json = BuildModelMetadata(
      config, absl::StrCat("{\"source\": \"CalibratedRandomModel\", \"seed\": ", seed,
                           ", \"logit_std\": ", logit_std, "}"));
  return file;
}

}  // namespace scn
