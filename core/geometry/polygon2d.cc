#include "core/geometry/polygon2d.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace scn {
namespace {

double Cross(const Eigen::Vector2d& o, const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
  return (a - o).x() * (b - o).y() - (a - o).y() * (b - o).x();
}

}  // namespace

Polygon2d ConvexHull2d(std::vector<Eigen::Vector2d> p) {
  std::sort(p.begin(), p.end(), [](const auto& a, const auto& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  if (p.size() < 3) return p;
  Polygon2d h(2 * p.size());
  size_t k = 0;
  for (size_t i = 0; i < p.size(); ++i) {
    while (k >= 2 && Cross(h[k - 2], h[k - 1], p[i]) <= 0) --k;
    h[k++] = p[i];
  }
  for (size_t i = p.size() - 1, t = k + 1; i > 0; --i) {
    while (k >= t && Cross(h[k - 2], h[k - 1], p[i - 1]) <= 0) --k;
    h[k++] = p[i - 1];
  }
  h.resize(k - 1);
  return h;
}

Polygon2d ClipToBox(Polygon2d poly, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi) {
  for (int axis = 0; axis < 2; ++axis) {
    for (int side = 0; side < 2; ++side) {
      const double bound = side == 0 ? lo[axis] : hi[axis];
      auto inside = [&](const Eigen::Vector2d& p) {
        return side == 0 ? p[axis] >= bound : p[axis] <= bound;
      };
      Polygon2d out;
      for (size_t i = 0; i < poly.size(); ++i) {
        const Eigen::Vector2d a = poly[i], b = poly[(i + 1) % poly.size()];
        if (inside(a)) out.push_back(a);
        if (inside(a) != inside(b) && a[axis] != b[axis]) {
          const double t = (bound - a[axis]) / (b[axis] - a[axis]);
          out.push_back(a + t * (b - a));
        }
      }
      poly = std::move(out);
    }
  }
  return poly;
}

double MinWidth(const Polygon2d& hull) {
  if (hull.size() < 3) return 0;
  // The narrowest direction of a convex polygon is normal to one of its
  // edges: for each edge, the farthest vertex from its line.
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < hull.size(); ++i) {
    const Eigen::Vector2d a = hull[i], b = hull[(i + 1) % hull.size()];
    const double len = (b - a).norm();
    if (len < 1e-12) continue;
    double far = 0;
    for (const auto& q : hull) far = std::max(far, std::abs(Cross(a, b, q)) / len);
    best = std::min(best, far);
  }
  return std::isfinite(best) ? best : 0;
}

bool InsideConvex(const Polygon2d& hull, const Eigen::Vector2d& q) {
  if (hull.size() < 3) return false;
  for (size_t i = 0; i < hull.size(); ++i) {
    if (Cross(hull[i], hull[(i + 1) % hull.size()], q) < 0) return false;
  }
  return true;
}

}  // namespace scn
