#include "core/engine/learned_inputs.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "core/common/random.h"
#include "core/common/status.h"

namespace scn {
namespace {

// Voxel coordinate along one axis, or -1 when outside [0, dim) (as
// core/model/inputs.cc, so assignments agree exactly).
inline int Cell(double p, double lower, double size, int dim) {
  const double f = std::floor((p - lower) / size);
  if (!(f >= 0 && f < dim)) return -1;
  return static_cast<int>(f);
}

}  // namespace

void SampleScene(const ModelConfig& c, int64_t budget, uint64_t seed, const float* cloud_M,
                 int64_t n, SortedScene* out) {
  const auto dims = c.GridDims();
  const int v = c.NumFineVoxels();
  const Vec3& lo = c.volume_lower;
  const Vec3& vs = c.voxel_size;
  auto fine_voxel = [&](const float* p) {
    const int a = Cell(p[0], lo.x(), vs.x(), dims[0]);
    const int b = Cell(p[1], lo.y(), vs.y(), dims[1]);
    const int d = Cell(p[2], lo.z(), vs.z(), dims[2]);
    return a < 0 || b < 0 || d < 0 ? -1 : (a * dims[1] + b) * dims[2] + d;
  };
  // Pass 1: count in-volume points.
  thread_local std::vector<int32_t> counts;
  counts.assign(v + 1, 0);
  int64_t total = 0;
  for (int64_t i = 0; i < n; ++i) total += fine_voxel(cloud_M + 3 * i) >= 0;
  const int64_t keep = std::min<int64_t>(total, budget);
  // Pass 2: select (Knuth's selection sampling when capping: a seeded uniform
  // subset in input order) and count points per voxel.
  thread_local std::vector<int32_t> kept_voxel;
  thread_local std::vector<int64_t> kept_index;
  kept_voxel.resize(keep);
  kept_index.resize(keep);
  Rng rng(Rng::Mix(seed, static_cast<uint64_t>(total)));
  int64_t seen = 0, taken = 0;
  for (int64_t i = 0; i < n && taken < keep; ++i) {
    const int x = fine_voxel(cloud_M + 3 * i);
    if (x < 0) continue;
    const bool take = keep == total || rng.Uniform() * static_cast<double>(total - seen) <
                                           static_cast<double>(keep - taken);
    ++seen;
    if (!take) continue;
    kept_voxel[taken] = x;
    kept_index[taken] = i;
    ++counts[x + 1];
    ++taken;
  }
  SCN_CHECK(taken == keep);
  // Pass 3: bucket by voxel, coordinates relative to the voxel centre.
  out->in_volume = total;
  out->start.resize(v + 1);
  out->start[0] = 0;
  for (int x = 0; x < v; ++x) out->start[x + 1] = out->start[x] + counts[x + 1];
  out->rel.resize(3 * keep);
  out->voxel.resize(keep);
  std::copy(out->start.begin(), out->start.end() - 1, counts.begin());
  for (int64_t j = 0; j < keep; ++j) {
    const int x = kept_voxel[j];
    const int pos = counts[x]++;
    const float* p = cloud_M + 3 * kept_index[j];
    const int a = x / (dims[1] * dims[2]), b = (x / dims[2]) % dims[1], d = x % dims[2];
    out->rel[3 * pos + 0] = static_cast<float>(p[0] - (lo.x() + (a + 0.5) * vs.x()));
    out->rel[3 * pos + 1] = static_cast<float>(p[1] - (lo.y() + (b + 0.5) * vs.y()));
    out->rel[3 * pos + 2] = static_cast<float>(p[2] - (lo.z() + (d + 0.5) * vs.z()));
    out->voxel[pos] = x;
  }
}

absl::StatusOr<SampledObject> SampleObject(const ModelConfig& c, uint64_t seed,
                                           const float* cloud_O, int64_t n) {
  SampledObject out;
  Vec3& centroid = out.centroid_O;
  for (int64_t i = 0; i < n; ++i)
    centroid += Vec3(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]);
  centroid /= static_cast<double>(n);
  constexpr double kMaxObjectRadius = 100.0;
  for (int64_t i = 0; i < n; ++i) {
    const Vec3 d = Vec3(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]) - centroid;
    if (!(d.cwiseAbs().maxCoeff() <= kMaxObjectRadius))
      return absl::InvalidArgumentError(
          absl::StrCat("object cloud point ", i, " lies more than ", kMaxObjectRadius,
                       " m from the cloud's centroid (clouds are in metres)"));
  }
  const int64_t m = c.object_points;
  PointCloud& xyz = out.centred;
  xyz.resize(m, 3);
  auto put = [&](int64_t s, int64_t i) {
    for (int k = 0; k < 3; ++k)
      xyz(s, k) = static_cast<float>(static_cast<double>(cloud_O[3 * i + k]) - centroid[k]);
  };
  if (n <= m) {
    for (int64_t s = 0; s < m; ++s) put(s, s % n);
  } else {
    Rng rng(Rng::Mix(seed ^ 0x0b1ec7ULL, static_cast<uint64_t>(n)));
    int64_t taken = 0;
    for (int64_t i = 0; i < n && taken < m; ++i)
      if (rng.Uniform() * static_cast<double>(n - i) < static_cast<double>(m - taken))
        put(taken++, i);
    SCN_CHECK(taken == m);
  }
  return out;
}

QueryGeometry QueryGeometryOf(const ModelConfig& c) {
  return QueryGeometry{Aabb{c.volume_lower, c.volume_upper}, c.volume_lower, 2.0 * c.voxel_size,
                       c.CoarseGridDims()};
}

}  // namespace scn
