#include "core/training/pair_inputs.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/geometry/pose_rows.h"

namespace scn {

QueryInput PrepareQueries(const ModelConfig& config, const PoseArray& poses) {
  const auto dims = config.CoarseGridDims();
  const Vec3& lo = config.volume_lower;
  const Vec3 coarse = 2.0 * config.voxel_size;
  const Aabb volume{config.volume_lower, config.volume_upper};
  QueryInput q;
  const int64_t n = poses.rows();
  q.in_volume.assign(n, 0);
  q.features.reserve(9 * n);
  q.voxel.reserve(n);
  q.index.reserve(n);
  for (int64_t i = 0; i < n; ++i) {
    const Eigen::Vector3d t(poses(i, 0), poses(i, 1), poses(i, 2));
    Eigen::Quaterniond quat(poses(i, 3), poses(i, 4), poses(i, 5), poses(i, 6));
    const double norm = quat.norm();
    if (!t.allFinite() || !(norm > 1e-6) || !std::isfinite(norm)) continue;
    // Every checker's volume rule (core/geometry/pose_rows.h); inside it the
    // cell is clamped to the grid, as the engine's (learned_inputs.cc), so a
    // position just below an upper face whose quotient rounds up stays in.
    if (!PointInVolume(t.data(), volume)) continue;
    auto cell = [&](int r) {
      const double u = std::floor((t[r] - lo[r]) / coarse[r]);
      return static_cast<int>(std::clamp(u, 0.0, static_cast<double>(dims[r] - 1)));
    };
    const int a = cell(0), b = cell(1), c = cell(2);
    q.in_volume[i] = 1;
    quat.coeffs() /= norm;
    const Mat3 R = quat.toRotationMatrix();
    const Vec3 centre =
        lo + Vec3((a + 0.5) * coarse.x(), (b + 0.5) * coarse.y(), (c + 0.5) * coarse.z());
    const Vec3 off = t - centre;
    const float f[9] = {
        static_cast<float>(off.x()), static_cast<float>(off.y()), static_cast<float>(off.z()),
        static_cast<float>(R(0, 0)), static_cast<float>(R(1, 0)), static_cast<float>(R(2, 0)),
        static_cast<float>(R(0, 1)), static_cast<float>(R(1, 1)), static_cast<float>(R(2, 1))};
    q.features.insert(q.features.end(), f, f + 9);
    q.voxel.push_back((a * dims[1] + b) * dims[2] + c);
    q.index.push_back(static_cast<int32_t>(i));
  }
  return q;
}

absl::StatusOr<PreparedPair> PreparePair(const ModelConfig& config, const PairSample& pair) {
  if (static_cast<int64_t>(pair.labels.size()) != pair.poses.rows()) {
    return absl::InvalidArgumentError(absl::StrCat("pair ", pair.pair_index, " has ",
                                                   pair.poses.rows(), " poses but ",
                                                   pair.labels.size(), " labels"));
  }
  PreparedPair p;
  p.pair_index = pair.pair_index;
  p.scene = PrepareScene(config, pair.scene_cloud_M);
  auto object = PrepareObject(config, pair.object_cloud_Q);
  if (!object.ok()) {
    return absl::InvalidArgumentError(
        absl::StrCat("pair ", pair.pair_index, ": ", object.status().message()));
  }
  p.object = *std::move(object);
  p.queries = PrepareQueries(config, pair.poses);
  p.labels.resize(p.queries.size());
  for (int64_t i = 0; i < p.queries.size(); ++i) {
    p.labels[i] = pair.labels[p.queries.index[i]] ? 1.0f : 0.0f;
  }
  return p;
}

}  // namespace scn
