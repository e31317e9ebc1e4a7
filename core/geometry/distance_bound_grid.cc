#include "core/geometry/distance_bound_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"

namespace scn {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Squared distance transform of one line (Felzenszwalb and Huttenlocher's
// lower envelope of parabolas): d[i] = min_j (f[j] + (i - j)^2), in cell
// units. v, z and out are scratch of n, n + 1 and n.
void Transform1d(const double* f, int n, std::vector<int>& v, std::vector<double>& z,
                 double* out) {
  int k = -1;
  for (int q = 0; q < n; ++q) {
    if (f[q] == kInf) continue;
    double s = -kInf;
    while (k >= 0) {
      s = ((f[q] + q * q) - (f[v[k]] + v[k] * v[k])) / (2.0 * (q - v[k]));
      if (s > z[k]) break;
      --k;
    }
    ++k;
    v[k] = q;
    z[k] = k == 0 ? -kInf : s;
    z[k + 1] = kInf;
  }
  if (k < 0) {
    std::fill(out, out + n, kInf);
    return;
  }
  int j = 0;
  for (int q = 0; q < n; ++q) {
    while (z[j + 1] < q) ++j;
    const double d = q - v[j];
    out[q] = d * d + f[v[j]];
  }
}

}  // namespace

absl::StatusOr<DistanceBoundGrid> DistanceBoundGrid::Build(const float* points, int64_t n,
                                                           const Aabb& box, double cell_m,
                                                           double unit_m) {
  if (!box.min.allFinite() || !box.max.allFinite() || !(box.min.array() < box.max.array()).all())
    return absl::InvalidArgumentError("DistanceBoundGrid: the box must be finite and non-empty");
  if (!(cell_m > 0 && std::isfinite(cell_m)) || !(unit_m > 0 && std::isfinite(unit_m)))
    return absl::InvalidArgumentError(absl::StrFormat(
        "DistanceBoundGrid: cell %g m and unit %g m must be positive and finite", cell_m, unit_m));
  if (n < 0 || (n > 0 && points == nullptr))
    return absl::InvalidArgumentError("DistanceBoundGrid: bad point count or null points");
  DistanceBoundGrid g;
  g.box_ = box;
  g.cell_ = cell_m;
  g.unit_ = unit_m;
  int64_t cells = 1;
  for (int r = 0; r < 3; ++r) {
    const double d = std::ceil(box.extent()[r] / cell_m);
    if (d > (1 << 26)) return absl::InvalidArgumentError("DistanceBoundGrid: too many cells");
    g.dims_[r] = std::max(1, static_cast<int>(d));
    cells *= g.dims_[r];
    if (cells > (int64_t{1} << 26))
      return absl::InvalidArgumentError(
          absl::StrFormat("DistanceBoundGrid: more than %d cells", 1 << 26));
  }
  const int X = g.dims_[0], Y = g.dims_[1], Z = g.dims_[2];
  auto at = [&](int x, int y, int z) { return (static_cast<int64_t>(x) * Y + y) * Z + z; };
  std::vector<double> f(cells, kInf);
  for (int64_t i = 0; i < n; ++i) {
    const float* p = points + 3 * i;
    if (!(std::isfinite(p[0]) && std::isfinite(p[1]) && std::isfinite(p[2]))) continue;
    int c[3];
    bool inside = true;
    for (int r = 0; r < 3 && inside; ++r) {
      inside = p[r] >= box.min[r] && p[r] <= box.max[r];
      c[r] = std::clamp(static_cast<int>(std::floor((p[r] - box.min[r]) / cell_m)), 0,
                        g.dims_[r] - 1);
    }
    if (!inside) continue;
    double& cell = f[at(c[0], c[1], c[2])];
    if (cell != 0) ++g.occupied_;
    cell = 0;
  }
  // Three passes of the 1-D transform, one per axis.
  const int longest = std::max({X, Y, Z});
  std::vector<double> line(longest), out(longest), z(longest + 1);
  std::vector<int> v(longest);
  auto pass = [&](int len, auto index_of, int64_t lines, auto line_start) {
    for (int64_t l = 0; l < lines; ++l) {
      const int64_t base = line_start(l);
      for (int i = 0; i < len; ++i) line[i] = f[index_of(base, i)];
      Transform1d(line.data(), len, v, z, out.data());
      for (int i = 0; i < len; ++i) f[index_of(base, i)] = out[i];
    }
  };
  // z lines: contiguous.
  pass(Z, [](int64_t b, int i) { return b + i; }, static_cast<int64_t>(X) * Y,
       [&](int64_t l) { return l * Z; });
  // y lines: stride Z.
  pass(Y, [&](int64_t b, int i) { return b + static_cast<int64_t>(i) * Z; },
       static_cast<int64_t>(X) * Z,
       [&](int64_t l) { return (l / Z) * Y * Z + l % Z; });
  // x lines: stride Y * Z.
  pass(X, [&](int64_t b, int i) { return b + static_cast<int64_t>(i) * Y * Z; },
       static_cast<int64_t>(Y) * Z, [](int64_t l) { return l; });
  g.bound_.resize(cells);
  const double diagonal = std::sqrt(3.0) * cell_m;
  for (int64_t c = 0; c < cells; ++c) {
    const double d = f[c] == kInf ? kInf : std::sqrt(f[c]) * cell_m - diagonal;
    const double units = std::floor(std::max(0.0, d) / unit_m);
    g.bound_[c] = static_cast<uint8_t>(std::min(units, 255.0));
  }
  return g;
}

double DistanceBoundGrid::LowerBound(const double* x) const {
  int c[3];
  for (int r = 0; r < 3; ++r) {
    if (!(x[r] >= box_.min[r] && x[r] <= box_.max[r])) return 0.0;
    c[r] = std::min(static_cast<int>((x[r] - box_.min[r]) / cell_), dims_[r] - 1);
  }
  return unit_ * bound_[(static_cast<int64_t>(c[0]) * dims_[1] + c[1]) * dims_[2] + c[2]];
}

}  // namespace scn
