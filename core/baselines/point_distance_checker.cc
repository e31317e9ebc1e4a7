#include "core/baselines/point_distance_checker.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "absl/strings/str_format.h"
#include "core/common/stopwatch.h"

namespace scn::baselines {
namespace {

// Cells of side `cell` over the volume plus one cell of margin on every
// side, so that a query point outside the grid is more than `cell` (>=
// clearance) away from every kept scene point.
struct Grid {
  float origin[3];
  float inv_cell;
  int dims[3];
  int64_t num_cells() const { return int64_t{dims[0]} * dims[1] * dims[2]; }
  int64_t Flat(int i, int j, int k) const { return (int64_t{i} * dims[1] + j) * dims[2] + k; }
  // False when p lies outside the grid (or is not finite). The bound is
  // tested in float before the conversion: a float beyond int's range
  // converted to int is undefined behaviour.
  bool Cell(const float* p, int* ijk) const {
    for (int a = 0; a < 3; ++a) {
      const float u = (p[a] - origin[a]) * inv_cell;
      if (!(u >= 0.f && u < static_cast<float>(dims[a]))) return false;
      const int i = static_cast<int>(u);
      if (i >= dims[a]) return false;  // u rounded up to dims[a] in float
      ijk[a] = i;
    }
    return true;
  }
};

// Blocks of kBlock^3 cells with each block's Chebyshev distance, in blocks,
// to the nearest block holding a scene point (0: this one; capped at 255).
constexpr int kBlock = 4;
struct CoarseGrid {
  int dims[3] = {0, 0, 0};
  std::vector<uint8_t> dist;
  int64_t Flat(int i, int j, int k) const { return (int64_t{i} * dims[1] + j) * dims[2] + k; }
};

class PointDistanceScene final : public SceneEncoding {
 public:
  size_t bytes() const override {
    return sizeof(*this) + near.size() + coarse.dist.size() + cell_start.size() * sizeof(int32_t) +
           points.size() * sizeof(float);
  }
  Grid grid;
  std::vector<uint8_t> near;  // 1: a scene point lies in this cell or a neighbour
  CoarseGrid coarse;
  std::vector<int32_t> cell_start;  // CSR over cells into points (num_cells + 1)
  std::vector<float> points;        // kept points, sorted by cell, x y z
};

class PointDistanceObject final : public ObjectEncoding {
 public:
  size_t bytes() const override { return sizeof(*this) + points.size() * sizeof(float); }
  std::vector<float> points;  // x y z in O
  double radius = 0;          // largest distance of a point from centroid_O
};

}  // namespace

PointDistanceChecker::PointDistanceChecker(const PointDistanceOptions& options)
    : options_(options) {}

absl::StatusOr<std::unique_ptr<PointDistanceChecker>> PointDistanceChecker::Create(
    const PointDistanceOptions& options) {
  if (!(options.clearance >= 0.002 && options.clearance <= 0.1))
    return absl::InvalidArgumentError(absl::StrFormat(
        "point-distance clearance %g m is outside [0.002, 0.1]", options.clearance));
  const Vec3 extent = options.volume_M.extent();
  if (!(extent.array() > 0).all())
    return absl::InvalidArgumentError("point-distance scene volume is empty");
  if (options.max_object_points < 0)
    return absl::InvalidArgumentError("point-distance max_object_points is negative");
  std::unique_ptr<PointDistanceChecker> checker(new PointDistanceChecker(options));
  // Cells slightly larger than the clearance, so float rounding of a cell
  // index can never hide a neighbour closer than the clearance.
  checker->cell_ = options.clearance * 1.001;
  int64_t cells = 1;
  for (int a = 0; a < 3; ++a) {
    checker->dims_[a] = static_cast<int>(std::ceil(extent[a] / checker->cell_)) + 2;
    cells *= checker->dims_[a];
  }
  if (cells > (int64_t{1} << 26))
    return absl::InvalidArgumentError(absl::StrFormat(
        "point-distance grid would need %d cells (limit 64M): raise the clearance", cells));
  checker->origin_M_ = options.volume_M.min - Vec3::Constant(checker->cell_);
  return checker;
}

CheckerCapabilities PointDistanceChecker::capabilities() const {
  CheckerCapabilities caps;
  caps.name = "point-distance";
  caps.exact = true;
  caps.probabilistic = false;
  caps.default_threshold = 0.5;
  caps.volume_M = options_.volume_M;
  return caps;
}

absl::StatusOr<std::shared_ptr<const SceneEncoding>> PointDistanceChecker::DoEncodeScene(
    const float* cloud_M, int64_t n) const {
  const auto t0 = SteadyClock::now();
  auto scene = std::make_shared<PointDistanceScene>();
  Grid& g = scene->grid;
  for (int a = 0; a < 3; ++a) {
    g.origin[a] = static_cast<float>(origin_M_[a]);
    g.dims[a] = dims_[a];
  }
  g.inv_cell = static_cast<float>(1.0 / cell_);
  const int64_t num_cells = g.num_cells();

  // Bin the points that lie inside the volume: sort (cell, index) pairs,
  // then one pass builds the CSR offsets. (Fresh memory is slow to touch
  // here, so the grid-sized arrays are only cell_start and dist.)
  const Aabb& vol = options_.volume_M;
  std::vector<std::pair<int64_t, int32_t>> binned;
  binned.reserve(n);
  for (int64_t i = 0; i < n; ++i) {
    const float* p = cloud_M + 3 * i;
    if (p[0] < vol.min.x() || p[0] > vol.max.x() || p[1] < vol.min.y() || p[1] > vol.max.y() ||
        p[2] < vol.min.z() || p[2] > vol.max.z())
      continue;
    int ijk[3];
    if (!g.Cell(p, ijk)) continue;  // cannot happen inside the volume; be safe
    binned.emplace_back(g.Flat(ijk[0], ijk[1], ijk[2]), static_cast<int32_t>(i));
  }
  std::sort(binned.begin(), binned.end());
  const int64_t kept = static_cast<int64_t>(binned.size());
  scene->points.resize(3 * kept);
  scene->cell_start.resize(num_cells + 1);
  int64_t next = 0;
  for (int64_t c = 0; c <= num_cells; ++c) {
    scene->cell_start[c] = static_cast<int32_t>(next);
    while (next < kept && binned[next].first == c) ++next;
  }
  for (int64_t k = 0; k < kept; ++k)
    for (int a = 0; a < 3; ++a) scene->points[3 * k + a] = cloud_M[3 * binned[k].second + a];

  // Dilated occupancy: the 27 cells around every occupied cell.
  scene->near.assign(num_cells, 0);
  const int64_t stride_i = int64_t{g.dims[1]} * g.dims[2], stride_j = g.dims[2];
  auto unflat = [&](int64_t c, int* ijk) {
    ijk[0] = static_cast<int>(c / stride_i);
    ijk[1] = static_cast<int>((c / stride_j) % g.dims[1]);
    ijk[2] = static_cast<int>(c % stride_j);
  };
  // Coarse blocks of kBlock^3 cells, for the whole-pose cull.
  CoarseGrid& cg = scene->coarse;
  for (int a = 0; a < 3; ++a) cg.dims[a] = (g.dims[a] + kBlock - 1) / kBlock;
  const int64_t num_blocks = int64_t{cg.dims[0]} * cg.dims[1] * cg.dims[2];
  cg.dist.assign(num_blocks, 255);
  std::vector<int64_t> frontier;
  for (int64_t k = 0; k < kept; ++k) {
    const int64_t c = binned[k].first;
    if (k > 0 && binned[k - 1].first == c) continue;
    int ijk[3];
    unflat(c, ijk);
    for (int di = -1; di <= 1; ++di)
      for (int dj = -1; dj <= 1; ++dj)
        for (int dk = -1; dk <= 1; ++dk) {
          const int ii = ijk[0] + di, jj = ijk[1] + dj, kk = ijk[2] + dk;
          if (ii < 0 || jj < 0 || kk < 0 || ii >= g.dims[0] || jj >= g.dims[1] || kk >= g.dims[2])
            continue;
          scene->near[g.Flat(ii, jj, kk)] = 1;
        }
    const int64_t b = cg.Flat(ijk[0] / kBlock, ijk[1] / kBlock, ijk[2] / kBlock);
    if (cg.dist[b] != 0) {
      cg.dist[b] = 0;
      frontier.push_back(b);
    }
  }
  // Chebyshev distance in blocks to the nearest occupied block (capped at
  // 255): breadth-first over the 26-neighbourhood of a small grid.
  std::vector<int64_t> next_frontier;
  for (int d = 1; d < 255 && !frontier.empty(); ++d) {
    next_frontier.clear();
    for (const int64_t b : frontier) {
      const int i = static_cast<int>(b / (int64_t{cg.dims[1]} * cg.dims[2]));
      const int j = static_cast<int>((b / cg.dims[2]) % cg.dims[1]);
      const int k = static_cast<int>(b % cg.dims[2]);
      for (int di = -1; di <= 1; ++di)
        for (int dj = -1; dj <= 1; ++dj)
          for (int dk = -1; dk <= 1; ++dk) {
            const int ii = i + di, jj = j + dj, kk = k + dk;
            if (ii < 0 || jj < 0 || kk < 0 || ii >= cg.dims[0] || jj >= cg.dims[1] ||
                kk >= cg.dims[2])
              continue;
            const int64_t bb = cg.Flat(ii, jj, kk);
            if (cg.dist[bb] > d) {
              cg.dist[bb] = static_cast<uint8_t>(d);
              next_frontier.push_back(bb);
            }
          }
    }
    frontier.swap(next_frontier);
  }

  scene->points_in = n;
  scene->points_kept = kept;
  scene->points_outside = n - kept;
  scene->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const SceneEncoding>(std::move(scene));
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> PointDistanceChecker::DoEncodeObject(
    const float* cloud_O, int64_t n) const {
  const auto t0 = SteadyClock::now();
  auto object = std::make_shared<PointDistanceObject>();
  Vec3 sum = Vec3::Zero();
  for (int64_t i = 0; i < n; ++i)
    sum += Vec3(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]);
  object->centroid_O = sum / static_cast<double>(n);
  const int64_t m = (options_.max_object_points > 0 && n > options_.max_object_points)
                        ? options_.max_object_points
                        : n;
  object->points.resize(3 * m);
  for (int64_t j = 0; j < m; ++j) {
    const int64_t i = (m == n) ? j : (j * n) / m;  // evenly spread over the index range
    for (int a = 0; a < 3; ++a) object->points[3 * j + a] = cloud_O[3 * i + a];
  }
  for (int64_t j = 0; j < m; ++j)
    object->radius = std::max(
        object->radius,
        (Vec3(object->points[3 * j], object->points[3 * j + 1], object->points[3 * j + 2]) -
         object->centroid_O)
            .norm());
  object->points_in = n;
  object->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const ObjectEncoding>(std::move(object));
}

absl::Status PointDistanceChecker::DoScorePoses(const SceneEncoding& scene_base,
                                                const ObjectEncoding& object_base,
                                                const float* poses, int64_t n, float* probabilities,
                                                uint8_t* out_of_volume) const {
  const auto* scene = dynamic_cast<const PointDistanceScene*>(&scene_base);
  const auto* object = dynamic_cast<const PointDistanceObject*>(&object_base);
  if (scene == nullptr || object == nullptr)
    return absl::InvalidArgumentError("point-distance: encodings come from another checker");
  const Grid& g = scene->grid;
  const float r2 = static_cast<float>(options_.clearance * options_.clearance);
  const Aabb& vol = options_.volume_M;
  const int64_t m = static_cast<int64_t>(object->points.size() / 3);
  const float* op = object->points.data();
  const Vec3& c = object->centroid_O;

  for (int64_t q = 0; q < n; ++q) {
    const float* X = poses + 12 * q;
    double c_M[3];
    if (!CentroidInVolume(X, c, vol, c_M)) {
      probabilities[q] = 0.f;
      out_of_volume[q] = 1;
      continue;
    }
    out_of_volume[q] = 0;
    // Whole-pose cull: every scene point is at least (D - 1) blocks from
    // the centroid's block when the nearest occupied block is D away.
    {
      const float cf[3] = {static_cast<float>(c_M[0]), static_cast<float>(c_M[1]),
                           static_cast<float>(c_M[2])};
      int ijk[3];
      if (g.Cell(cf, ijk)) {
        const int D =
            scene->coarse
                .dist[scene->coarse.Flat(ijk[0] / kBlock, ijk[1] / kBlock, ijk[2] / kBlock)];
        if ((D - 1) * kBlock * cell_ > object->radius + options_.clearance + 1e-4) {
          probabilities[q] = 0.f;
          continue;
        }
      }
    }
    bool hit = false;
    for (int64_t j = 0; j < m && !hit; ++j) {
      const float* o = op + 3 * j;
      float p[3];
      for (int r = 0; r < 3; ++r)
        p[r] = X[3 * r] * o[0] + X[3 * r + 1] * o[1] + X[3 * r + 2] * o[2] + X[9 + r];
      int ijk[3];
      if (!g.Cell(p, ijk) || !scene->near[g.Flat(ijk[0], ijk[1], ijk[2])]) continue;
      const int i0 = std::max(ijk[0] - 1, 0), i1 = std::min(ijk[0] + 1, g.dims[0] - 1);
      const int j0 = std::max(ijk[1] - 1, 0), j1 = std::min(ijk[1] + 1, g.dims[1] - 1);
      const int k0 = std::max(ijk[2] - 1, 0), k1 = std::min(ijk[2] + 1, g.dims[2] - 1);
      for (int i = i0; i <= i1 && !hit; ++i)
        for (int jj = j0; jj <= j1 && !hit; ++jj) {
          // Cells k0..k1 are contiguous in the CSR order.
          const int32_t s = scene->cell_start[g.Flat(i, jj, k0)];
          const int32_t e = scene->cell_start[g.Flat(i, jj, k1) + 1];
          for (int32_t t = s; t < e; ++t) {
            const float* sp = scene->points.data() + 3 * t;
            const float dx = sp[0] - p[0], dy = sp[1] - p[1], dz = sp[2] - p[2];
            if (dx * dx + dy * dy + dz * dz < r2) {
              hit = true;
              break;
            }
          }
        }
    }
    probabilities[q] = hit ? 1.f : 0.f;
  }
  return absl::OkStatus();
}

}  // namespace scn::baselines
