#include "core/perception/shape_completion.h"

#include <algorithm>
#include <cmath>
#include <vector>

#include "core/geometry/polygon2d.h"

namespace scn::perception {
namespace {

// The table frame: u, v span the plane, n is its normal (up).
struct TableFrame {
  Vec3 n, u, v;
  double offset;
  explicit TableFrame(const Plane& plane) : n(plane.normal_B), offset(plane.offset_m) {
    u = (std::abs(n.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(n).normalized();
    v = n.cross(u);
  }
  double Height(const Vec3& p) const { return n.dot(p) + offset; }
  Eigen::Vector2d Project(const Vec3& p) const { return {u.dot(p), v.dot(p)}; }
  Vec3 Lift(const Eigen::Vector2d& q, double h) const {
    // The point of the plane under the origin is -offset * n.
    return q.x() * u + q.y() * v + (h - offset) * n;
  }
};

double Perimeter(const Polygon2d& hull) {
  double sum = 0;
  for (size_t i = 0; i < hull.size(); ++i) sum += (hull[(i + 1) % hull.size()] - hull[i]).norm();
  return sum;
}

}  // namespace

absl::StatusOr<CompletedSurface> CompleteOnTable(const PointCloud& points_B, const Plane& table_B,
                                                 const ShapeCompletionOptions& o) {
  if (!(o.layer_m > 0) || !(o.spacing_m > 0) || o.max_points < 1 || !std::isfinite(o.layer_m) ||
      !std::isfinite(o.spacing_m)) {
    return absl::InvalidArgumentError(
        "CompleteOnTable: layer_m and spacing_m must be positive, max_points >= 1");
  }
  if (!table_B.normal_B.allFinite() || std::abs(table_B.normal_B.norm() - 1) > 1e-6 ||
      !std::isfinite(table_B.offset_m)) {
    return absl::InvalidArgumentError("CompleteOnTable: the table normal must be a unit vector");
  }
  if (!points_B.allFinite()) {
    return absl::InvalidArgumentError("CompleteOnTable: non-finite point");
  }
  CompletedSurface out;
  out.points_B.resize(0, 3);
  out.normals_B.resize(0, 3);
  if (points_B.rows() < 3) return out;

  const TableFrame frame(table_B);
  std::vector<double> height(points_B.rows());
  std::vector<Eigen::Vector2d> flat(points_B.rows());
  for (Eigen::Index i = 0; i < points_B.rows(); ++i) {
    const Vec3 p = points_B.row(i).cast<double>().transpose();
    height[i] = std::max(0.0, frame.Height(p));
    flat[i] = frame.Project(p);
    out.height_m = std::max(out.height_m, height[i]);
  }
  // (less a rounding margin: a 5 cm box in float must not get a sixth layer)
  const int layers = std::max(1, static_cast<int>(std::ceil(out.height_m / o.layer_m - 1e-4)));

  // Cross-sections, from the bottom up; each keeps the points at or above it.
  std::vector<Polygon2d> hulls(layers);
  for (int k = 0; k < layers; ++k) {
    std::vector<Eigen::Vector2d> above;
    for (size_t i = 0; i < flat.size(); ++i)
      if (height[i] >= k * o.layer_m) above.push_back(flat[i]);
    hulls[k] = ConvexHull2d(std::move(above));
  }
  if (hulls[0].size() < 3) return out;  // a line: no cross-section to infer

  // Spacing grows when the budget would be exceeded (very large objects).
  double area = 0;
  for (size_t i = 0; i < hulls[0].size(); ++i) {
    const auto& a = hulls[0][i];
    const auto& b = hulls[0][(i + 1) % hulls[0].size()];
    area += 0.5 * (a.x() * b.y() - a.y() * b.x());
  }
  double wall_area = 0;
  if (o.walls)
    for (int k = 0; k < layers; ++k) wall_area += Perimeter(hulls[k]) * o.layer_m;
  const double estimate = (wall_area + (o.bottom ? area : 0)) / (o.spacing_m * o.spacing_m);
  const double spacing =
      estimate > o.max_points ? o.spacing_m * std::sqrt(estimate / o.max_points) : o.spacing_m;

  std::vector<Vec3> pts, nrm;
  for (int k = 0; k < (o.walls ? layers : 0); ++k) {
    const Polygon2d& hull = hulls[k];
    if (hull.size() < 3) continue;
    ++out.num_layers;
    const double z0 = k * o.layer_m, z1 = std::min((k + 1) * o.layer_m, out.height_m);
    for (size_t e = 0; e < hull.size(); ++e) {
      const Eigen::Vector2d a = hull[e], b = hull[(e + 1) % hull.size()];
      const double len = (b - a).norm();
      if (len < 1e-9) continue;
      // Counter-clockwise: the outward normal is the edge turned clockwise.
      const Eigen::Vector2d d = (b - a) / len;
      const Vec3 normal = (d.y() * frame.u - d.x() * frame.v).normalized();
      const int along = std::max(1, static_cast<int>(std::floor(len / spacing)));
      for (int s = 0; s < along; ++s) {
        const Eigen::Vector2d q = a + (b - a) * ((s + 0.5) / along);
        for (double z = z0 + 0.5 * spacing; z < z1; z += spacing) {
          pts.push_back(frame.Lift(q, z));
          nrm.push_back(normal);
        }
      }
    }
  }
  if (o.bottom) {
    const Polygon2d& hull = hulls[0];
    Eigen::Vector2d lo = hull[0], hi = hull[0];
    for (const auto& q : hull) {
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
    for (double x = lo.x() + 0.5 * spacing; x < hi.x(); x += spacing)
      for (double y = lo.y() + 0.5 * spacing; y < hi.y(); y += spacing)
        if (InsideConvex(hull, {x, y})) {
          pts.push_back(frame.Lift({x, y}, 0));
          nrm.push_back(-frame.n);
        }
  }
  out.points_B.resize(static_cast<Eigen::Index>(pts.size()), 3);
  out.normals_B.resize(static_cast<Eigen::Index>(pts.size()), 3);
  for (size_t i = 0; i < pts.size(); ++i) {
    out.points_B.row(i) = pts[i].cast<float>().transpose();
    out.normals_B.row(i) = nrm[i].cast<float>().transpose();
  }
  return out;
}

}  // namespace scn::perception
