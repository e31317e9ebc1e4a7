#include "core/model/inputs.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

#include "core/common/status.h"

namespace scn {
namespace {

inline float Dist2(const float* a, const float* b) {
  const float dx = a[0] - b[0], dy = a[1] - b[1], dz = a[2] - b[2];
  return dx * dx + dy * dy + dz * dz;
}

// The sampling loops below run four points at a time with SSE2, which
// every x86-64 CPU has (other targets take the scalar lanes). Lane
// arithmetic is IEEE float in Dist2's order, so results are bit-identical
// to a scalar loop.
constexpr int kLanes = 4;
#if defined(__SSE2__)
using V4 = __m128;
inline V4 Splat(float v) { return _mm_set1_ps(v); }
inline V4 Load(const float* p) { return _mm_loadu_ps(p); }
inline void Store(float* p, V4 v) { _mm_storeu_ps(p, v); }
inline V4 Dist2(V4 px, V4 py, V4 pz, V4 qx, V4 qy, V4 qz) {
  const V4 dx = _mm_sub_ps(px, qx), dy = _mm_sub_ps(py, qy), dz = _mm_sub_ps(pz, qz);
  return _mm_add_ps(_mm_add_ps(_mm_mul_ps(dx, dx), _mm_mul_ps(dy, dy)), _mm_mul_ps(dz, dz));
}
inline V4 Min(V4 a, V4 b) { return _mm_min_ps(a, b); }  // a < b ? a : b, per lane
inline V4 Max(V4 a, V4 b) { return _mm_max_ps(a, b); }
inline int LessMask(V4 a, V4 b) { return _mm_movemask_ps(_mm_cmplt_ps(a, b)); }
inline int EqualMask(V4 a, V4 b) { return _mm_movemask_ps(_mm_cmpeq_ps(a, b)); }
inline float Lane(V4 v, int l) {
  alignas(16) float f[4];
  _mm_store_ps(f, v);
  return f[l];
}
#else
struct V4 {
  float f[4];
};
inline V4 Splat(float v) { return V4{{v, v, v, v}}; }
inline V4 Load(const float* p) { return V4{{p[0], p[1], p[2], p[3]}}; }
inline void Store(float* p, V4 v) { std::copy(v.f, v.f + 4, p); }
inline V4 Dist2(V4 px, V4 py, V4 pz, V4 qx, V4 qy, V4 qz) {
  V4 r;
  for (int l = 0; l < 4; ++l) {
    const float dx = px.f[l] - qx.f[l], dy = py.f[l] - qy.f[l], dz = pz.f[l] - qz.f[l];
    r.f[l] = dx * dx + dy * dy + dz * dz;
  }
  return r;
}
inline V4 Min(V4 a, V4 b) {
  for (int l = 0; l < 4; ++l) a.f[l] = a.f[l] < b.f[l] ? a.f[l] : b.f[l];
  return a;
}
inline V4 Max(V4 a, V4 b) {
  for (int l = 0; l < 4; ++l) a.f[l] = a.f[l] > b.f[l] ? a.f[l] : b.f[l];
  return a;
}
inline int LessMask(V4 a, V4 b) {
  int m = 0;
  for (int l = 0; l < 4; ++l) m |= (a.f[l] < b.f[l]) << l;
  return m;
}
inline int EqualMask(V4 a, V4 b) {
  int m = 0;
  for (int l = 0; l < 4; ++l) m |= (a.f[l] == b.f[l]) << l;
  return m;
}
inline float Lane(V4 v, int l) { return v.f[l]; }
#endif

// Points as padded x, y, z arrays; lanes past n hold a point so far away
// that its squared distance to anything is +inf.
struct Soa {
  Soa(const float* xyz, int64_t n) : padded((n + kLanes - 1) / kLanes * kLanes) {
    constexpr float kFar = 1e30f;
    x.assign(padded, kFar);
    y.assign(padded, kFar);
    z.assign(padded, kFar);
    for (int64_t i = 0; i < n; ++i) {
      x[i] = xyz[3 * i];
      y[i] = xyz[3 * i + 1];
      z[i] = xyz[3 * i + 2];
    }
  }
  int64_t padded;
  std::vector<float> x, y, z;
};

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
  // Padding lanes hold distance -1, which no update can raise (true squared
  // distances are >= 0), so they are never the farthest.
  const Soa p(xyz, n);
  std::vector<float> dist(p.padded, -1.0f);
  std::fill(dist.begin(), dist.begin() + n, std::numeric_limits<float>::infinity());
  int64_t last = 0;
  out.push_back(0);
  for (int64_t s = 1; s < m; ++s) {
    const V4 cx = Splat(p.x[last]), cy = Splat(p.y[last]), cz = Splat(p.z[last]);
    V4 best = Splat(-1.0f);
    for (int64_t i = 0; i < p.padded; i += kLanes) {
      const V4 d2 = Dist2(Load(&p.x[i]), Load(&p.y[i]), Load(&p.z[i]), cx, cy, cz);
      const V4 d = Min(d2, Load(&dist[i]));  // std::min(dist, d2)
      Store(&dist[i], d);
      best = Max(d, best);
    }
    float best_d = Lane(best, 0);
    for (int l = 1; l < kLanes; ++l) best_d = std::max(best_d, Lane(best, l));
    // The lowest index at the maximum, as a strict "d > best" scan keeps.
    const V4 target = Splat(best_d);
    int64_t pick = 0;
    for (;; pick += kLanes) {
      const int eq = EqualMask(Load(&dist[pick]), target);
      if (eq != 0) {
        pick += __builtin_ctz(eq);
        break;
      }
    }
    out.push_back(static_cast<int32_t>(pick));
    last = pick;
  }
  return out;
}

void BallQuery(const float* points, int64_t n, const float* centres, int64_t m, float radius, int k,
               int32_t* out, int32_t* hits) {
  const float r2 = radius * radius;
  const Soa p(points, n);
  const V4 vr2 = Splat(r2);
  for (int64_t c = 0; c < m; ++c) {
    const float* q = centres + 3 * c;
    const V4 qx = Splat(q[0]), qy = Splat(q[1]), qz = Splat(q[2]);
    int32_t* row = out + c * k;
    int count = 0;
    for (int64_t i = 0; i < p.padded && count < k; i += kLanes) {
      int inside = LessMask(Dist2(Load(&p.x[i]), Load(&p.y[i]), Load(&p.z[i]), qx, qy, qz), vr2);
      for (; inside != 0 && count < k; inside &= inside - 1)
        row[count++] = static_cast<int32_t>(i + __builtin_ctz(inside));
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
    if (hits != nullptr) hits[c] = std::max(count, 1);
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
  in.n1.resize(s1);
  BallQuery(xyz.data(), n, in.c1.data(), s1, static_cast<float>(config.sa1.radius), k1,
            idx1.data(), in.n1.data());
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
  in.n2.resize(s2);
  BallQuery(in.c1.data(), s1, in.c2.data(), s2, static_cast<float>(config.sa2.radius), k2,
            in.idx2.data(), in.n2.data());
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

}  // namespace scn
