#include "core/model/inputs.h"

#include <cmath>
#include <limits>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"

namespace scn {
namespace {

inline float Dist2(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// Voxel coordinate along one axis, or -1 when outside [0, dim).
inline int Cell(double p, double lower, double size, int dim) {
  const double f = std::floor((p - lower) / size);
  if (!(f >= 0 && f < dim)) return -1;
  return static_cast<int>(f);
}

}  // namespace

std::vector<int32_t> FarthestPointSample(const float* xyz, int64_t n, int64_t m) {
  SCN_CHECK(m >= 0 && m <= n);
  std::vector<int32_t> out;
  out.reserve(m);
  if (m == 0) return out;
  std::vector<float> dist(n, std::numeric_limits<float>::infinity());
  int64_t last = 0;
  out.push_back(0);
  for (int64_t s = 1; s < m; ++s) {
    const float* c = xyz + 3 * last;
    int64_t best = 0;
    float best_d = -1.0f;
    for (int64_t i = 0; i < n; ++i) {
      const float d = std::min(dist[i], Dist2(xyz + 3 * i, c));
      dist[i] = d;
      if (d > best_d) {
        best_d = d;
        best = i;
      }
    }
    out.push_back(static_cast<int32_t>(best));
    last = best;
  }
  return out;
}

void BallQuery(const float* points, int64_t n, const float* centres, int64_t m, float radius, int k,
               int32_t* out) {
  const float r2 = radius * radius;
  for (int64_t c = 0; c < m; ++c) {
    const float* q = centres + 3 * c;
    int32_t* row = out + c * k;
    int count = 0;
    for (int64_t i = 0; i < n && count < k; ++i) {
      if (Dist2(points + 3 * i, q) < r2) row[count++] = static_cast<int32_t>(i);
    }
    if (count == 0) {
      float best = std::numeric_limits<float>::infinity();
      for (int64_t i = 0; i < n; ++i) {
        const float d = Dist2(points + 3 * i, q);
        if (d < best) {
          best = d;
          row[0] = static_cast<int32_t>(i);
        }
      }
      count = n > 0 ? 1 : 0;
      if (n == 0) row[0] = 0;
    }
    for (int j = count; j < k; ++j) row[j] = row[0];
  }
}

SceneInput PrepareScene(const ModelConfig& config, const PointCloud& scene_M) {
  const auto dims = config.GridDims();
  const Vec3& lo = config.volume_lower;
  const Vec3& vs = config.voxel_size;
  std::vector<int64_t> keep;
  std::vector<int32_t> cell;
  keep.reserve(scene_M.rows());
  cell.reserve(scene_M.rows());
  for (int64_t i = 0; i < scene_M.rows(); ++i) {
    const double x = scene_M(i, 0), y = scene_M(i, 1), z = scene_M(i, 2);
    const int a = Cell(x, lo.x(), vs.x(), dims[0]);
    const int b = Cell(y, lo.y(), vs.y(), dims[1]);
    const int c = Cell(z, lo.z(), vs.z(), dims[2]);
    if (a < 0 || b < 0 || c < 0) continue;
    keep.push_back(i);
    cell.push_back((a * dims[1] + b) * dims[2] + c);
  }
  const int64_t total = static_cast<int64_t>(keep.size());
  const int64_t n = std::min<int64_t>(total, config.scene_points);
  SceneInput in;
  in.rel.resize(3 * n);
  in.voxel.resize(n);
  for (int64_t s = 0; s < n; ++s) {
    const int64_t k = n == total ? s : s * total / n;
    const int64_t i = keep[k];
    const int v = cell[k];
    const int a = v / (dims[1] * dims[2]), b = (v / dims[2]) % dims[1], c = v % dims[2];
    in.rel[3 * s + 0] = static_cast<float>(scene_M(i, 0) - (lo.x() + (a + 0.5) * vs.x()));
    in.rel[3 * s + 1] = static_cast<float>(scene_M(i, 1) - (lo.y() + (b + 0.5) * vs.y()));
    in.rel[3 * s + 2] = static_cast<float>(scene_M(i, 2) - (lo.z() + (c + 0.5) * vs.z()));
    in.voxel[s] = v;
  }
  return in;
}

absl::StatusOr<ObjectInput> PrepareObject(const ModelConfig& config, const PointCloud& object_Q) {
  const int64_t n_in = object_Q.rows();
  if (n_in == 0) return absl::InvalidArgumentError("object cloud is empty");
  if (!object_Q.allFinite())
    return absl::InvalidArgumentError("object cloud has non-finite points");
  const int64_t n = config.object_points;
  std::vector<float> xyz(3 * n);
  for (int64_t s = 0; s < n; ++s) {
    const int64_t i = n_in >= n ? s * n_in / n : s % n_in;
    for (int k = 0; k < 3; ++k) xyz[3 * s + k] = object_Q(i, k);
  }
  const int s1 = config.sa1.centroids, k1 = config.sa1.neighbours;
  const int s2 = config.sa2.centroids, k2 = config.sa2.neighbours;
  ObjectInput in;
  const auto fps1 = FarthestPointSample(xyz.data(), n, s1);
  in.c1.resize(3 * s1);
  for (int c = 0; c < s1; ++c) {
    for (int k = 0; k < 3; ++k) in.c1[3 * c + k] = xyz[3 * fps1[c] + k];
  }
  std::vector<int32_t> idx1(static_cast<size_t>(s1) * k1);
  BallQuery(xyz.data(), n, in.c1.data(), s1, static_cast<float>(config.sa1.radius), k1,
            idx1.data());
  in.g1.resize(static_cast<size_t>(s1) * k1 * 3);
  for (int c = 0; c < s1; ++c) {
    for (int j = 0; j < k1; ++j) {
      const int32_t p = idx1[c * k1 + j];
      for (int k = 0; k < 3; ++k) {
        in.g1[(static_cast<size_t>(c) * k1 + j) * 3 + k] = xyz[3 * p + k] - in.c1[3 * c + k];
      }
    }
  }
  const auto fps2 = FarthestPointSample(in.c1.data(), s1, s2);
  in.c2.resize(3 * s2);
  for (int c = 0; c < s2; ++c) {
    for (int k = 0; k < 3; ++k) in.c2[3 * c + k] = in.c1[3 * fps2[c] + k];
  }
  in.idx2.resize(static_cast<size_t>(s2) * k2);
  BallQuery(in.c1.data(), s1, in.c2.data(), s2, static_cast<float>(config.sa2.radius), k2,
            in.idx2.data());
  in.g2.resize(static_cast<size_t>(s2) * k2 * 3);
  for (int c = 0; c < s2; ++c) {
    for (int j = 0; j < k2; ++j) {
      const int32_t p = in.idx2[c * k2 + j];
      for (int k = 0; k < 3; ++k) {
        in.g2[(static_cast<size_t>(c) * k2 + j) * 3 + k] = in.c1[3 * p + k] - in.c2[3 * c + k];
      }
    }
  }
  return in;
}

QueryInput PrepareQueries(const ModelConfig& config, const PoseArray& poses) {
  const auto dims = config.CoarseGridDims();
  const Vec3& lo = config.volume_lower;
  const Vec3 coarse = 2.0 * config.voxel_size;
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
    const int a = Cell(t.x(), lo.x(), coarse.x(), dims[0]);
    const int b = Cell(t.y(), lo.y(), coarse.y(), dims[1]);
    const int c = Cell(t.z(), lo.z(), coarse.z(), dims[2]);
    if (a < 0 || b < 0 || c < 0) continue;
    // The coarse grid spans exactly the volume, so "valid coarse voxel" and
    // "inside [lower, upper)" agree.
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
