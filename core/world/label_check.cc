#include "core/world/label_check.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "core/geometry/mesh_properties.h"
#include "core/world/collision.h"
#include "core/world/queries.h"

namespace scn {
namespace {

// Closest point on a triangle (Ericson's region tests), returned as distance.
Vec3 ClosestOnTriangle(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return a;
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return b;
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return a + ab * (d1 / (d1 - d3));
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return c;
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return a + ac * (d2 / (d2 - d6));
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0)
    return b + (c - b) * ((d4 - d3) / ((d4 - d3) + (d5 - d6)));
  const double denom = 1.0 / (va + vb + vc);
  return a + ab * (vb * denom) + ac * (vc * denom);
}

// A solid for signed distance queries: triangles and bounds in one frame.
struct Solid {
  TriangleMesh mesh;
  Aabb bounds;
  PointCloud surface;  // samples on its own surface, same frame
};

Solid MakeSolid(const TriangleMesh& mesh, const LabelCheckOptions& o, uint64_t seed) {
  Solid s;
  s.mesh = mesh;
  s.bounds = ComputeBounds(mesh);
  const double area = ComputeSurfaceArea(mesh);
  const int n = std::clamp(static_cast<int>(area / (o.point_spacing * o.point_spacing)), 64,
                           o.max_points);
  s.surface = SampleSurfacePoints(mesh, n, seed);
  return s;
}

// Signed distance of p to a closed solid: negative inside.
double SignedDistance(const Solid& s, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  double winding = 0;
  const auto& V = s.mesh.vertices;
  for (int64_t f = 0; f < s.mesh.num_faces(); ++f) {
    const Vec3 a = V.row(s.mesh.faces(f, 0)).transpose(), b = V.row(s.mesh.faces(f, 1)).transpose(),
               c = V.row(s.mesh.faces(f, 2)).transpose();
    best = std::min(best, (ClosestOnTriangle(p, a, b, c) - p).squaredNorm());
    winding += TriangleSolidAngle(a - p, b - p, c - p);
  }
  const double d = std::sqrt(best);
  return winding / (4 * M_PI) > 0.5 ? -d : d;
}

double BoxSignedDistance(const Vec3& p, const Vec3& lo, const Vec3& hi) {
  const Vec3 c = 0.5 * (lo + hi), h = 0.5 * (hi - lo);
  const Vec3 q = (p - c).cwiseAbs() - h;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return outside + inside;
}

bool NearBox(const Aabb& b, const Vec3& p, double margin) {
  return (p.array() >= b.min.array() - margin).all() && (p.array() <= b.max.array() + margin).all();
}

}  // namespace

double PointTriangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  return (ClosestOnTriangle(p, a, b, c) - p).norm();
}

LabelCheckResult CheckLabels(const PairSample& pair, const std::vector<int64_t>& query_indices,
                             const LabelCheckOptions& o) {
  LabelCheckResult r;
  const Solid query = MakeSolid(pair.object_mesh_Q, o, pair.seed ^ 0x51);
  std::vector<Solid> scene;
  for (size_t k = 0; k < pair.scene_meshes_M.size(); ++k)
    scene.push_back(MakeSolid(pair.scene_meshes_M[k], o, pair.seed + k));
  const Vec3 table_lo(-0.5 * o.table_size_x, -0.5 * o.table_size_y, -o.table_thickness);
  const Vec3 table_hi(0.5 * o.table_size_x, 0.5 * o.table_size_y, 0.0);

  for (int64_t qi : query_indices) {
    const Pose X_MQ = PoseFromRow(pair.poses, qi);
    const Pose X_QM = X_MQ.inverse();
    const Aabb qb_M = TransformBounds(X_MQ, query.bounds);
    double min_sd = std::numeric_limits<double>::infinity();
    // Query surface against the table and each scene solid.
    for (int64_t i = 0; i < query.surface.rows(); ++i) {
      const Vec3 p = X_MQ * query.surface.row(i).cast<double>().transpose();
      min_sd = std::min(min_sd, BoxSignedDistance(p, table_lo, table_hi));
      for (const Solid& s : scene)
        if (NearBox(s.bounds, p, o.margin)) min_sd = std::min(min_sd, SignedDistance(s, p));
    }
    // Scene surfaces against the query (a query swallowing an object).
    for (const Solid& s : scene) {
      if (!NearBox(qb_M, s.bounds.center(), 0.5 * s.bounds.extent().maxCoeff() + o.margin))
        continue;
      for (int64_t i = 0; i < s.surface.rows(); ++i) {
        const Vec3 p_M = s.surface.row(i).cast<double>().transpose();
        if (!NearBox(qb_M, p_M, o.margin)) continue;
        min_sd = std::min(min_sd, SignedDistance(query, X_QM * p_M));
      }
    }
    ++r.queries;
    if (std::abs(min_sd) < o.margin) {
      ++r.near_contact;
      continue;
    }
    const bool sdf_collides = min_sd < 0;
    if (sdf_collides == (pair.labels[qi] != 0)) {
      ++r.agree;
    } else {
      ++r.disagree;
      r.disagreeing.push_back(qi);
    }
  }
  return r;
}

}  // namespace scn
