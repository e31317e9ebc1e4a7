#include "core/baselines/point_field.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"

namespace scn::baselines {

Aabb ScalarGrid::bounds() const {
  Aabb b;
  b.min = origin;
  b.max = origin + pitch * Vec3(std::max(0, dims.x() - 1), std::max(0, dims.y() - 1),
                                std::max(0, dims.z() - 1));
  return b;
}

float ScalarGrid::Sample(const Vec3& p) const {
  const double inv = 1.0 / pitch;
  const double fx = (p.x() - origin.x()) * inv, fy = (p.y() - origin.y()) * inv,
               fz = (p.z() - origin.z()) * inv;
  // Written so that NaN lands outside too.
  if (!(fx >= 0 && fx < dims.x() - 1 && fy >= 0 && fy < dims.y() - 1 && fz >= 0 &&
        fz < dims.z() - 1))
    return kOutside;
  const int i = static_cast<int>(fx), j = static_cast<int>(fy), k = static_cast<int>(fz);
  const float tx = static_cast<float>(fx - i), ty = static_cast<float>(fy - j),
              tz = static_cast<float>(fz - k);
  const int64_t sx = 1, sy = dims.x(), sz = int64_t{dims.x()} * dims.y();
  const float* v = values.data() + Index(i, j, k);
  const float c00 = v[0] + tx * (v[sx] - v[0]);
  const float c10 = v[sy] + tx * (v[sy + sx] - v[sy]);
  const float c01 = v[sz] + tx * (v[sz + sx] - v[sz]);
  const float c11 = v[sz + sy] + tx * (v[sz + sy + sx] - v[sz + sy]);
  const float c0 = c00 + ty * (c10 - c00);
  const float c1 = c01 + ty * (c11 - c01);
  return c0 + tz * (c1 - c0);
}

float ScalarGrid::Sample(float x, float y, float z) const { return Sample(Vec3(x, y, z)); }

double EffectiveBand(const PointFieldOptions& options) {
  return options.band > 0 ? options.band : options.radius + 2.0 * options.pitch;
}

absl::Status ValidatePointFieldOptions(const PointFieldOptions& o) {
  if (!(std::isfinite(o.pitch) && o.pitch > 0))
    return absl::InvalidArgumentError(absl::StrFormat("field pitch %g must be > 0", o.pitch));
  if (!(std::isfinite(o.radius) && o.radius > 0))
    return absl::InvalidArgumentError(absl::StrFormat("field radius %g must be > 0", o.radius));
  if (!(std::isfinite(o.band) && o.band >= 0))
    return absl::InvalidArgumentError(absl::StrFormat("field band %g must be >= 0", o.band));
  const double band = EffectiveBand(o);
  if (band < o.radius + std::sqrt(3.0) * o.pitch)
    return absl::InvalidArgumentError(absl::StrFormat(
        "field band %g m is below radius + sqrt(3) pitch = %g m: cells crossed by the surface "
        "would hold clamped values",
        band, o.radius + std::sqrt(3.0) * o.pitch));
  if (o.max_nodes <= 0) return absl::InvalidArgumentError("field max_nodes must be > 0");
  return absl::OkStatus();
}

namespace {

constexpr double kBoundsTolerance = 1e-6;  // m

// Space below the highest solid node of each column becomes solid: f -> -f
// keeps the field continuous across the shell. Layer 0 stays as it is so
// the boundary nodes remain outside and the level set stays closed.
void FillBelow(ScalarGrid* g) {
  const int nx = g->dims.x(), ny = g->dims.y(), nz = g->dims.z();
  for (int j = 0; j < ny; ++j) {
    for (int i = 0; i < nx; ++i) {
      int top = -1;
      for (int k = nz - 1; k >= 0; --k)
        if (g->values[g->Index(i, j, k)] < 0) {
          top = k;
          break;
        }
      for (int k = 1; k < top; ++k) {
        float& v = g->values[g->Index(i, j, k)];
        if (v > 0) v = -v;
      }
    }
  }
}

}  // namespace

absl::StatusOr<ScalarGrid> BuildPointField(const float* points, int64_t n, const Aabb& bounds,
                                           const PointFieldOptions& options) {
  absl::Status st = ValidatePointFieldOptions(options);
  if (!st.ok()) return st;
  if (n <= 0 || points == nullptr) return absl::InvalidArgumentError("point field: no points");
  if (!bounds.min.allFinite() || !bounds.max.allFinite() ||
      !(bounds.min.array() <= bounds.max.array()).all())
    return absl::InvalidArgumentError("point field: bounds must be finite with min <= max");

  const double pitch = options.pitch, radius = options.radius, band = EffectiveBand(options);
  const double pad = radius + pitch;
  ScalarGrid g;
  g.pitch = pitch;
  g.origin = bounds.min - Vec3::Constant(pad);
  double nodes = 1;
  for (int a = 0; a < 3; ++a) {
    const double cells = std::ceil((bounds.extent()[a] + 2 * pad) / pitch);
    nodes *= cells + 1;
    if (cells + 1 > 2e9 || nodes > static_cast<double>(options.max_nodes))
      return absl::ResourceExhaustedError(absl::StrFormat(
          "point field: a %g m grid over bounds of %g x %g x %g m needs more than %d nodes", pitch,
          bounds.extent().x(), bounds.extent().y(), bounds.extent().z(), options.max_nodes));
    g.dims[a] = static_cast<int>(cells) + 1;
  }
  // Squared distances first, clamped at band^2.
  const float band2 = static_cast<float>(band * band);
  g.values.assign(g.num_nodes(), band2);
  const double inv = 1.0 / pitch;
  // Float clouds against double bounds: a point on the boundary may round
  // just outside it, so allow a micrometre.
  const Aabb accept{bounds.min - Vec3::Constant(kBoundsTolerance),
                    bounds.max + Vec3::Constant(kBoundsTolerance)};
  std::vector<float> dx2;
  for (int64_t s = 0; s < n; ++s) {
    const Vec3 p(points[3 * s], points[3 * s + 1], points[3 * s + 2]);
    if (!accept.Contains(p)) continue;
    const Vec3 f = (p - g.origin) * inv;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(0, static_cast<int>(std::ceil(f[a] - band * inv)));
      hi[a] = std::min(g.dims[a] - 1, static_cast<int>(std::floor(f[a] + band * inv)));
    }
    dx2.resize(hi[0] - lo[0] + 1);
    for (int i = lo[0]; i <= hi[0]; ++i) {
      const double d = g.origin.x() + i * pitch - p.x();
      dx2[i - lo[0]] = static_cast<float>(d * d);
    }
    for (int k = lo[2]; k <= hi[2]; ++k) {
      const double dz = g.origin.z() + k * pitch - p.z();
      const float dz2 = static_cast<float>(dz * dz);
      if (dz2 >= band2) continue;
      for (int j = lo[1]; j <= hi[1]; ++j) {
        const double dy = g.origin.y() + j * pitch - p.y();
        const float dyz2 = dz2 + static_cast<float>(dy * dy);
        if (dyz2 >= band2) continue;
        float* row = g.values.data() + g.Index(lo[0], j, k);
        for (int i = 0; i <= hi[0] - lo[0]; ++i) row[i] = std::min(row[i], dyz2 + dx2[i]);
      }
    }
  }
  const float r = static_cast<float>(radius);
  for (float& v : g.values) v = std::sqrt(v) - r;
  if (options.fill_below) FillBelow(&g);
  return g;
}

absl::StatusOr<ScalarGrid> BuildPointField(const PointCloud& cloud, const Aabb& bounds,
                                           const PointFieldOptions& options) {
  return BuildPointField(cloud.data(), cloud.rows(), bounds, options);
}

absl::StatusOr<ScalarGrid> BuildPointField(const PointCloud& cloud,
                                           const PointFieldOptions& options) {
  if (cloud.rows() == 0) return absl::InvalidArgumentError("point field: no points");
  Aabb b;
  b.min = cloud.colwise().minCoeff().transpose().cast<double>();
  b.max = cloud.colwise().maxCoeff().transpose().cast<double>();
  return BuildPointField(cloud, b, options);
}

absl::Status ValidateOccupancyGridOptions(const OccupancyGridOptions& o) {
  if (!(std::isfinite(o.pitch) && o.pitch > 0))
    return absl::InvalidArgumentError(absl::StrFormat("occupancy pitch %g must be > 0", o.pitch));
  if (o.max_nodes <= 0) return absl::InvalidArgumentError("occupancy max_nodes must be > 0");
  return absl::OkStatus();
}

absl::StatusOr<ScalarGrid> BuildOccupancyGrid(const float* points, int64_t n,
                                              const OccupancyGridOptions& options) {
  absl::Status st = ValidateOccupancyGridOptions(options);
  if (!st.ok()) return st;
  if (n <= 0 || points == nullptr) return absl::InvalidArgumentError("occupancy grid: no points");
  Vec3 lo = Vec3::Constant(std::numeric_limits<double>::infinity()), hi = -lo;
  for (int64_t s = 0; s < n; ++s) {
    const Vec3 p(points[3 * s], points[3 * s + 1], points[3 * s + 2]);
    if (!p.allFinite())
      return absl::InvalidArgumentError(
          absl::StrFormat("occupancy grid: point %d is NaN or infinite", s));
    lo = lo.cwiseMin(p);
    hi = hi.cwiseMax(p);
  }
  const double pitch = options.pitch;
  ScalarGrid g;
  g.pitch = pitch;
  g.origin = lo - Vec3::Constant(pitch);  // one empty layer below the lowest index
  double nodes = 1;
  for (int a = 0; a < 3; ++a) {
    // Highest rounded index, plus the padding layer on each side.
    const double count = std::round((hi[a] - lo[a]) / pitch) + 3;
    nodes *= count;
    if (count > 2e9 || nodes > static_cast<double>(options.max_nodes))
      return absl::ResourceExhaustedError(absl::StrFormat(
          "occupancy grid: a %g m grid over %g x %g x %g m needs more than %d nodes", pitch,
          hi.x() - lo.x(), hi.y() - lo.y(), hi.z() - lo.z(), options.max_nodes));
    g.dims[a] = static_cast<int>(count);
  }
  g.values.assign(g.num_nodes(), kEmpty);
  for (int64_t s = 0; s < n; ++s) {
    int idx[3];
    for (int a = 0; a < 3; ++a)
      idx[a] = static_cast<int>(std::round((points[3 * s + a] - lo[a]) / pitch)) + 1;
    g.values[g.Index(idx[0], idx[1], idx[2])] = kOccupied;
  }
  return g;
}

absl::StatusOr<ScalarGrid> BuildOccupancyGrid(const PointCloud& cloud,
                                              const OccupancyGridOptions& options) {
  return BuildOccupancyGrid(cloud.data(), cloud.rows(), options);
}

}  // namespace scn::baselines
