// Scalar fields on regular grids, and the narrow-band distance field of a
// point cloud that every reconstruction baseline is built on.
//
// The point field of a cloud P with ball radius r is
//   f(x) = min(d(x, P), band) - r,   d(x, P) = distance to the nearest point,
// so f < 0 inside the union of balls of radius r around the points (the
// "solid" the cloud stands for), f = 0 on its boundary (what marching cubes
// extracts) and f > 0 outside. It is an unsigned distance shifted by r, not
// a true signed distance: inside the balls it only reaches -r. Distances are
// exact (nearest point, not an approximation) within `band` of some point;
// nodes farther away hold band - r, so the field is a continuous clamp.
//
// Partial views: a depth camera sees only the surfaces facing it, so the
// union of balls is a thin shell around them and anything behind a surface
// would count as free. With `fill_below` the space below the highest solid
// node of each vertical grid column (+z up) is made solid too (its nodes get
// -f, continuous across the shell), down to the grid's second lowest layer.
// That is the table-top assumption of the datasets: scene and object clouds
// are rendered by a camera above the table, with +z up in both M and the
// object's frame Q (Q is M translated). It over-fills under overhangs
// (handles, lips) and is wrong for clouds seen from below.
#pragma once

#include <cstdint>
#include <limits>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn::baselines {

// Values on the nodes of a regular grid: node (i, j, k) lies at
// origin + pitch * (i, j, k), in whatever frame the grid was built in.
// `values` has dims.x * dims.y * dims.z entries, x fastest:
// index (k * dims.y + j) * dims.x + i. Immutable once built; thread-safe.
struct ScalarGrid {
  Vec3 origin = Vec3::Zero();                      // node (0, 0, 0), m
  double pitch = 0;                                // node spacing, m
  Eigen::Vector3i dims = Eigen::Vector3i::Zero();  // nodes per axis
  std::vector<float> values;
  // What Sample returns outside the grid: "far from everything".
  static constexpr float kOutside = std::numeric_limits<float>::max();

  int64_t num_nodes() const { return int64_t{dims.x()} * dims.y() * dims.z(); }
  int64_t Index(int i, int j, int k) const { return (int64_t{k} * dims.y() + j) * dims.x() + i; }
  float at(int i, int j, int k) const { return values[Index(i, j, k)]; }
  Vec3 Node(int i, int j, int k) const { return origin + pitch * Vec3(i, j, k); }
  // Box spanned by the nodes.
  Aabb bounds() const;
  size_t bytes() const { return sizeof(*this) + values.size() * sizeof(float); }
  // Trilinear interpolation at p (grid frame); kOutside when p is not inside
  // a grid cell (the last node layer on each axis counts as outside).
  float Sample(const Vec3& p) const;
  float Sample(float x, float y, float z) const;
};

struct PointFieldOptions {
  double pitch = 0.01;     // grid node spacing, m, > 0
  double radius = 0.0075;  // ball radius around each point, m, > 0
  // Distances are exact within `band` of a point (m); 0 picks
  // radius + 2 * pitch, the least that keeps every node of a cell crossed by
  // the zero level set exact (radius + sqrt(3) pitch), with a margin.
  double band = 0;
  bool fill_below = true;          // make the space below seen surfaces solid (above)
  int64_t max_nodes = 64'000'000;  // ResourceExhausted beyond this

  // Defaults measured against the labels of 60 validation pairs (123k
  // queries; docs/baselines.md): accuracy at threshold 0.5 peaks for ball
  // radii of about 0.75 pitch. Smaller balls stop covering grid nodes and
  // leave holes (scene radius 5 mm at a 1 cm pitch: recall 0.36); larger
  // ones inflate every surface (scene 1 cm: precision 0.93 -> 0.96 at 7.5 mm).
  // Scene clouds (32k points over the table, ~8 mm apart): 1 cm pitch,
  // 7.5 mm balls (a 5 mm pitch is no better and 8x the memory). Object
  // clouds (1,024 points, ~3-5 mm apart): 5 mm pitch, 4 mm balls.
  static PointFieldOptions SceneDefaults() { return {0.01, 0.0075, 0, true, 64'000'000}; }
  static PointFieldOptions ObjectDefaults() { return {0.005, 0.004, 0, true, 64'000'000}; }
};

// Effective band of the options (band, or its default when 0).
double EffectiveBand(const PointFieldOptions& options);

// InvalidArgument unless pitch, radius and band are finite and positive,
// band >= radius + sqrt(3) pitch, and max_nodes > 0.
absl::Status ValidatePointFieldOptions(const PointFieldOptions& options);

// The point field of `points` (n x 3, row-major float, metres) over
// `bounds` padded by radius + pitch on every side, so the outermost nodes
// are always outside (f > 0) and the zero level set is closed. Points more
// than 1 um outside `bounds` are ignored. InvalidArgument for bad options, no points
// or empty/non-finite bounds; ResourceExhausted when the grid would exceed
// max_nodes. Cost: n * (2 band / pitch + 1)^3 node updates.
absl::StatusOr<ScalarGrid> BuildPointField(const float* points, int64_t n, const Aabb& bounds,
                                           const PointFieldOptions& options);
absl::StatusOr<ScalarGrid> BuildPointField(const PointCloud& cloud, const Aabb& bounds,
                                           const PointFieldOptions& options);
// Same, over the bounding box of the points.
absl::StatusOr<ScalarGrid> BuildPointField(const PointCloud& cloud,
                                           const PointFieldOptions& options);

// Binary occupancy grid of a cloud, the published baseline's reconstruction:
// each point marks the grid node it rounds to, index
// round((p - p_min) / pitch) with p_min the cloud's per-axis minimum; no
// ball radius, no filling. Marked nodes hold kOccupied, all others kEmpty,
// so marching cubes at iso 0 puts every vertex at an edge midpoint, half a
// pitch from the occupied nodes. One empty layer pads every side: node
// (i, j, k) lies at p_min + pitch * (i - 1, j - 1, k - 1), the outermost
// nodes are empty and the iso-surface is closed. Sample() < 0 inside it.
struct OccupancyGridOptions {
  double pitch = 0.01;             // grid node spacing, m, > 0
  int64_t max_nodes = 64'000'000;  // ResourceExhausted beyond this
};
inline constexpr float kOccupied = -0.5f;
inline constexpr float kEmpty = 0.5f;

// InvalidArgument unless pitch is finite and positive and max_nodes > 0.
absl::Status ValidateOccupancyGridOptions(const OccupancyGridOptions& options);

// The occupancy grid of `points` (n x 3, row-major float, metres), over
// their bounding box. InvalidArgument for bad options, no points or a
// non-finite point; ResourceExhausted when the grid would exceed max_nodes.
// Cost: n + the grid's nodes.
absl::StatusOr<ScalarGrid> BuildOccupancyGrid(const float* points, int64_t n,
                                              const OccupancyGridOptions& options);
absl::StatusOr<ScalarGrid> BuildOccupancyGrid(const PointCloud& cloud,
                                              const OccupancyGridOptions& options);

}  // namespace scn::baselines
