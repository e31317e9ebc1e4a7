// The procedural shape library. Every generator builds its shells from two
// primitives, a revolved profile and a swept tube, which share one ring-grid
// triangulation, so closedness and winding are proved once (see AddRings).

#include "core/world/shapes.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <optional>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "core/geometry/mesh_properties.h"
#include "core/geometry/pose.h"

namespace scn {
namespace {

using Vec2 = Eigen::Vector2d;

// Size limits of generated objects (longest side, metres). The fit targets
// sit slightly inside [0.02, 0.30] so rounding never crosses the limits.
constexpr double kMinLongestSide = 0.021;
constexpr double kMaxLongestSide = 0.295;

class MeshBuilder {
 public:
  int AddVertex(const Vec3& p) {
    vertices_.push_back(p);
    return static_cast<int>(vertices_.size()) - 1;
  }
  void AddFace(int a, int b, int c) { faces_.push_back({a, b, c}); }

  // Joins rings of equal size m >= 3 into a band, ring i to ring i+1 (and
  // the last to the first when `closed_loop`), and fans optional cap points
  // onto the first and last ring. With s the direction from ring to ring
  // and theta the direction along a ring, a face's normal is
  // d(theta) x d(s); callers order their rings so that this points out
  // (revolve: rings counter-clockwise about +z, profile with the solid on
  // its left; tube: rings counter-clockwise about the tangent).
  void AddRings(const std::vector<std::vector<Vec3>>& rings, const std::optional<Vec3>& start_cap,
                const std::optional<Vec3>& end_cap, bool closed_loop) {
    SCN_CHECK(!rings.empty());
    const int m = static_cast<int>(rings[0].size());
    SCN_CHECK(m >= 3);
    const int n = static_cast<int>(rings.size());
    std::vector<int> base(n);
    for (int i = 0; i < n; ++i) {
      SCN_CHECK(static_cast<int>(rings[i].size()) == m);
      base[i] = static_cast<int>(vertices_.size());
      for (const Vec3& p : rings[i]) AddVertex(p);
    }
    const int num_bands = closed_loop ? n : n - 1;
    for (int i = 0; i < num_bands; ++i) {
      const int i1 = (i + 1) % n;
      for (int j = 0; j < m; ++j) {
        const int j1 = (j + 1) % m;
        const int a = base[i] + j, b = base[i] + j1;
        const int c = base[i1] + j1, d = base[i1] + j;
        AddFace(a, b, c);
        AddFace(a, c, d);
      }
    }
    if (start_cap) {
      const int p = AddVertex(*start_cap);
      for (int j = 0; j < m; ++j) AddFace(p, base[0] + (j + 1) % m, base[0] + j);
    }
    if (end_cap) {
      const int p = AddVertex(*end_cap);
      for (int j = 0; j < m; ++j) AddFace(base[n - 1] + j, base[n - 1] + (j + 1) % m, p);
    }
  }

  TriangleMesh Build() const {
    TriangleMesh mesh;
    mesh.vertices.resize(static_cast<Eigen::Index>(vertices_.size()), 3);
    for (size_t i = 0; i < vertices_.size(); ++i) mesh.vertices.row(i) = vertices_[i].transpose();
    mesh.faces.resize(static_cast<Eigen::Index>(faces_.size()), 3);
    for (size_t i = 0; i < faces_.size(); ++i) {
      for (int k = 0; k < 3; ++k) mesh.faces(i, k) = faces_[i][k];
    }
    return mesh;
  }

 private:
  std::vector<Vec3> vertices_;
  std::vector<std::array<int32_t, 3>> faces_;
};

double LogUniform(Rng& rng, double lo, double hi) {
  return std::exp(rng.Uniform(std::log(lo), std::log(hi)));
}

int UniformInt(Rng& rng, int lo, int hi) { return static_cast<int>(rng.UniformInt(lo, hi)); }

// sign(x) |x|^e, the superquadric / superellipse power.
double SignedPow(double x, double e) { return std::copysign(std::pow(std::abs(x), e), x); }

// Points on a circular arc in the (r, z) plane, angles (start, end], so the
// arc joins a profile whose last point is at angle `start`.
void AppendArc(const Vec2& center, double radius, double start, double end, int steps,
               std::vector<Vec2>* profile) {
  for (int k = 1; k <= steps; ++k) {
    const double a = start + (end - start) * k / steps;
    profile->push_back(center + radius * Vec2(std::cos(a), std::sin(a)));
  }
}

TriangleMesh SphereMesh(double radius, int rings, int segments) {
  std::vector<Vec2> profile;
  profile.emplace_back(0.0, -radius);
  AppendArc(Vec2::Zero(), radius, -M_PI / 2, M_PI / 2, rings + 1, &profile);
  profile.back() = Vec2(0.0, radius);  // exactly on the axis
  return RevolveProfile(profile, segments);
}

// Cylinder of radius r and height h centred at the origin, axis z.
TriangleMesh CenteredCylinderMesh(double r, double h, int segments) {
  return RevolveProfile({Vec2(0, -h / 2), Vec2(r, -h / 2), Vec2(r, h / 2), Vec2(0, h / 2)},
                        segments);
}

void TranslateMesh(const Vec3& t, TriangleMesh* mesh) { mesh->vertices.rowwise() += t.transpose(); }

// Drops vertices no face uses (convex hulls may keep interior points).
TriangleMesh CompactMesh(const TriangleMesh& mesh) {
  std::vector<int32_t> remap(mesh.num_vertices(), -1);
  int32_t next = 0;
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) {
      int32_t& slot = remap[mesh.faces(f, k)];
      if (slot < 0) slot = next++;
    }
  }
  TriangleMesh out;
  out.vertices.resize(next, 3);
  for (Eigen::Index v = 0; v < mesh.num_vertices(); ++v) {
    if (remap[v] >= 0) out.vertices.row(remap[v]) = mesh.vertices.row(v);
  }
  out.faces.resize(mesh.faces.rows(), 3);
  for (Eigen::Index f = 0; f < mesh.faces.rows(); ++f) {
    for (int k = 0; k < 3; ++k) out.faces(f, k) = remap[mesh.faces(f, k)];
  }
  return out;
}

// Scales the mesh (about the origin) so its longest side is inside the
// library's range, then puts the base centre at the origin.
void FitToTable(TriangleMesh* mesh) {
  Vec3 lo = mesh->vertices.colwise().minCoeff().transpose();
  Vec3 hi = mesh->vertices.colwise().maxCoeff().transpose();
  const double longest = (hi - lo).maxCoeff();
  double scale = 1.0;
  if (longest > kMaxLongestSide) scale = kMaxLongestSide / longest;
  if (longest < kMinLongestSide) scale = kMinLongestSide / longest;
  if (scale != 1.0) {
    mesh->vertices *= scale;
    lo *= scale;
    hi *= scale;
  }
  TranslateMesh(Vec3(-0.5 * (lo.x() + hi.x()), -0.5 * (lo.y() + hi.y()), -lo.z()), mesh);
}

// ---------------------------------------------------------------------------
// Generators. Each returns a raw mesh; GenerateShapeMesh fits it to the table.

TriangleMesh GenerateBox(Rng& rng) {
  const double longest = LogUniform(rng, 0.05, 0.22);
  Vec3 size(longest, longest * rng.Uniform(0.25, 1.0), longest * rng.Uniform(0.15, 1.0));
  for (int k = 0; k < 3; ++k) size[k] = std::max(size[k], 0.02);
  // Any side may be the long one: shuffle the axes.
  const int first = UniformInt(rng, 0, 2);
  std::swap(size[0], size[first]);
  if (rng.Bernoulli(0.5)) std::swap(size[1], size[2]);
  return MakeBoxMesh(size);
}

TriangleMesh GenerateCylinder(Rng& rng) {
  const double radius = LogUniform(rng, 0.015, 0.07);
  const double height = LogUniform(rng, 0.02, 0.22);
  const int segments = UniformInt(rng, 16, 40);
  std::vector<Vec2> profile;
  if (rng.Bernoulli(0.5)) {
    const double b = rng.Uniform(0.05, 0.25) * std::min(radius, 0.5 * height);
    profile = {Vec2(0, 0),
               Vec2(radius - b, 0),
               Vec2(radius, b),
               Vec2(radius, height - b),
               Vec2(radius - b, height),
               Vec2(0, height)};
  } else {
    profile = {Vec2(0, 0), Vec2(radius, 0), Vec2(radius, height), Vec2(0, height)};
  }
  return RevolveProfile(profile, segments);
}

TriangleMesh GenerateBowl(Rng& rng) {
  const double rim_r = rng.Uniform(0.045, 0.13);  // outer rim radius
  const double height = rim_r * rng.Uniform(0.35, 0.7);
  const double base_r = rim_r * rng.Uniform(0.35, 0.6);
  const double wall = rng.Uniform(0.003, 0.008);
  const double floor_z = rng.Uniform(0.004, 0.01);
  const int n = UniformInt(rng, 5, 8);  // samples of each wall curve
  const int segments = UniformInt(rng, 20, 36);

  // Walls are quarter ellipses from the base (horizontal tangent) to the rim
  // (vertical tangent); the inner one is the outer one moved in by `wall`
  // and up, which keeps it strictly inside.
  const double inner_base_r = base_r - wall, inner_rim_r = rim_r - wall;
  std::vector<Vec2> profile;
  profile.emplace_back(0, 0);
  for (int k = 0; k <= n; ++k) {
    const double a = 0.5 * M_PI * k / n;
    profile.emplace_back(base_r + (rim_r - base_r) * std::sin(a), height * (1 - std::cos(a)));
  }
  // Rounded rim: a half circle over the wall.
  AppendArc(Vec2(rim_r - 0.5 * wall, height), 0.5 * wall, 0.0, M_PI, 4, &profile);
  for (int k = n - 1; k >= 0; --k) {
    const double a = 0.5 * M_PI * k / n;
    profile.emplace_back(inner_base_r + (inner_rim_r - inner_base_r) * std::sin(a),
                         floor_z + (height - floor_z) * (1 - std::cos(a)));
  }
  profile.emplace_back(0, floor_z);
  return RevolveProfile(profile, segments);
}

TriangleMesh GenerateMug(Rng& rng) {
  const double r_bottom = rng.Uniform(0.028, 0.05);
  const double r_top = r_bottom * rng.Uniform(1.0, 1.15);
  const double height = rng.Uniform(0.06, 0.13);
  const double wall = rng.Uniform(0.004, 0.007);
  const double floor_z = rng.Uniform(0.005, 0.01);
  const double bevel = rng.Uniform(0.001, 0.003);
  const double fillet = rng.Uniform(0.002, 0.005);
  const int segments = UniformInt(rng, 24, 40);

  std::vector<Vec2> profile = {Vec2(0, 0), Vec2(r_bottom - bevel, 0), Vec2(r_bottom, bevel),
                               Vec2(r_top, height)};
  AppendArc(Vec2(r_top - 0.5 * wall, height), 0.5 * wall, 0.0, M_PI, 4, &profile);
  profile.emplace_back(r_bottom - wall, floor_z + fillet);
  profile.emplace_back(r_bottom - wall - fillet, floor_z);
  profile.emplace_back(0, floor_z);
  TriangleMesh cup = RevolveProfile(profile, segments);

  // Handle: a superellipse arc in the x-z plane whose ends start radially
  // from the middle of the wall, so its end caps are buried in the wall.
  const double tube_r = rng.Uniform(0.0035, 0.0065);
  const double reach = tube_r + rng.Uniform(0.008, 0.025);  // wall to tube centre
  const double margin = tube_r + 0.002;
  // Keep both ends between the floor and the rim.
  const double half_h =
      std::min(height * rng.Uniform(0.25, 0.38), 0.45 * (height - floor_z - 2 * margin));
  double center_z = height * rng.Uniform(0.45, 0.6);
  center_z = std::clamp(center_z, floor_z + half_h + margin, height - half_h - margin);
  const double expo = rng.Uniform(0.75, 1.0);
  const int rings = UniformInt(rng, 14, 20);
  const int sides = UniformInt(rng, 8, 12);
  auto wall_mid_x = [&](double z) {
    const double t = std::clamp((z - bevel) / (height - bevel), 0.0, 1.0);
    return r_bottom + (r_top - r_bottom) * t - 0.5 * wall;
  };
  const double x_lo = wall_mid_x(center_z - half_h), x_hi = wall_mid_x(center_z + half_h);
  std::vector<Vec3> centerline;
  for (int k = 0; k < rings; ++k) {
    const double phi = -0.5 * M_PI + M_PI * k / (rings - 1);
    const double s = SignedPow(std::sin(phi), expo);                // -1 .. 1
    const double c = std::pow(std::max(std::cos(phi), 0.0), expo);  // 0 .. 1 .. 0
    const double base_x = x_lo + (x_hi - x_lo) * 0.5 * (s + 1);
    centerline.emplace_back(base_x + (reach + 0.5 * wall) * c, 0.0, center_z + half_h * s);
  }
  TriangleMesh handle = SweepTube(centerline, tube_r, sides, /*closed_loop=*/false);
  return MergeMeshes({cup, handle});
}

TriangleMesh GenerateBottle(Rng& rng) {
  const double r0 = rng.Uniform(0.02, 0.045);
  const double r1 = r0 * rng.Uniform(0.85, 1.1);
  const double waist = r0 * rng.Uniform(-0.12, 0.05);
  const double body_h = rng.Uniform(0.06, 0.16);
  const double shoulder_h = std::min(r0, r1) * rng.Uniform(0.4, 1.2);
  const double neck_r = std::max(0.007, std::min(r0, r1) * rng.Uniform(0.3, 0.5));
  const double neck_h = rng.Uniform(0.01, 0.05);
  const double cap_r = neck_r + rng.Uniform(0.0005, 0.002);
  const double cap_h = rng.Uniform(0.008, 0.02);
  const double bevel = rng.Uniform(0.001, 0.004);
  const int body_steps = UniformInt(rng, 4, 6);
  const int shoulder_steps = UniformInt(rng, 5, 8);
  const bool round_shoulder = rng.Bernoulli(0.5);
  const int segments = UniformInt(rng, 20, 36);

  std::vector<Vec2> profile = {Vec2(0, 0), Vec2(r0 - bevel, 0), Vec2(r0, bevel)};
  for (int k = 1; k <= body_steps; ++k) {
    const double s = static_cast<double>(k) / body_steps;
    profile.emplace_back(r0 + (r1 - r0) * s + waist * std::sin(M_PI * s),
                         bevel + (body_h - bevel) * s);
  }
  for (int k = 1; k <= shoulder_steps; ++k) {
    const double s = static_cast<double>(k) / shoulder_steps;
    if (round_shoulder) {  // quarter ellipse
      profile.emplace_back(neck_r + (r1 - neck_r) * std::cos(0.5 * M_PI * s),
                           body_h + shoulder_h * std::sin(0.5 * M_PI * s));
    } else {  // cosine ramp
      profile.emplace_back(neck_r + (r1 - neck_r) * 0.5 * (1 + std::cos(M_PI * s)),
                           body_h + shoulder_h * s);
    }
  }
  profile.back().x() = neck_r;  // exact, cos(pi/2) is not 0
  const double neck_top = body_h + shoulder_h + neck_h;
  profile.emplace_back(neck_r, neck_top);
  profile.emplace_back(cap_r, neck_top);
  profile.emplace_back(cap_r, neck_top + cap_h);
  profile.emplace_back(0, neck_top + cap_h);
  return RevolveProfile(profile, segments);
}

TriangleMesh GenerateSuperquadric(Rng& rng) {
  const Vec3 half(LogUniform(rng, 0.015, 0.09), LogUniform(rng, 0.015, 0.09),
                  LogUniform(rng, 0.015, 0.09));
  const double e1 = rng.Uniform(0.2, 2.0);        // latitude (z) exponent
  const double e2 = rng.Uniform(0.2, 2.0);        // longitude (x-y) exponent
  const int num_lat = UniformInt(rng, 10, 16);    // interior rings
  const int num_lon = 4 * UniformInt(rng, 4, 7);  // keeps the x and y extremes sampled
  std::vector<std::vector<Vec3>> rings(num_lat, std::vector<Vec3>(num_lon));
  for (int i = 0; i < num_lat; ++i) {
    const double u = -0.5 * M_PI + M_PI * (i + 1) / (num_lat + 1);
    const double cu = SignedPow(std::cos(u), e1), su = SignedPow(std::sin(u), e1);
    for (int j = 0; j < num_lon; ++j) {
      const double v = 2 * M_PI * j / num_lon;
      rings[i][j] = Vec3(half.x() * cu * SignedPow(std::cos(v), e2),
                         half.y() * cu * SignedPow(std::sin(v), e2), half.z() * su);
    }
  }
  MeshBuilder builder;
  builder.AddRings(rings, Vec3(0, 0, -half.z()), Vec3(0, 0, half.z()), /*closed_loop=*/false);
  return builder.Build();
}

// One primitive of a union, placed by X_WP.
struct Primitive {
  int kind = 0;  // 0 box, 1 cylinder, 2 sphere
  Vec3 dims;     // box: full sides; cylinder: (r, r, h); sphere: (r, r, r)
  Pose X_WP = Pose::Identity();
};

// A point strictly inside the primitive, in W.
Vec3 PointInside(const Primitive& p, Rng& rng) {
  constexpr double kShrink = 0.75;
  Vec3 q_P;
  if (p.kind == 0) {
    q_P = Vec3(rng.Uniform(-0.5, 0.5) * p.dims.x(), rng.Uniform(-0.5, 0.5) * p.dims.y(),
               rng.Uniform(-0.5, 0.5) * p.dims.z());
  } else {
    Vec3 unit;  // rejection sampling in the unit ball (deterministic in rng)
    do {
      unit = Vec3(rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1));
    } while (unit.squaredNorm() > 1.0);
    if (p.kind == 1) {
      q_P = Vec3(unit.x() * p.dims.x(), unit.y() * p.dims.x(), rng.Uniform(-0.5, 0.5) * p.dims.z());
    } else {
      q_P = unit * p.dims.x();
    }
  }
  return p.X_WP * (kShrink * q_P);
}

TriangleMesh GenerateUnion(Rng& rng) {
  const int count = UniformInt(rng, 2, 4);
  std::vector<Primitive> prims;
  std::vector<TriangleMesh> shells;
  for (int i = 0; i < count; ++i) {
    Primitive p;
    p.kind = UniformInt(rng, 0, 2);
    int segments = 0, rings = 0;
    if (p.kind == 0) {
      p.dims = Vec3(LogUniform(rng, 0.02, 0.11), LogUniform(rng, 0.02, 0.11),
                    LogUniform(rng, 0.02, 0.11));
    } else if (p.kind == 1) {
      const double r = LogUniform(rng, 0.01, 0.045);
      p.dims = Vec3(r, r, LogUniform(rng, 0.02, 0.12));
      segments = UniformInt(rng, 16, 28);
    } else {
      const double r = LogUniform(rng, 0.012, 0.05);
      p.dims = Vec3(r, r, r);
      rings = UniformInt(rng, 7, 11);
      segments = UniformInt(rng, 12, 20);
    }
    const Mat3 R = RandomRotation(rng);
    Vec3 center = Vec3::Zero();
    if (i > 0) {
      // The centre lies inside an earlier primitive, so the two overlap.
      center = PointInside(prims[UniformInt(rng, 0, i - 1)], rng);
    }
    p.X_WP = MakePose(R, center);
    TriangleMesh shell = p.kind == 0   ? MakeBoxMesh(p.dims)
                         : p.kind == 1 ? CenteredCylinderMesh(p.dims.x(), p.dims.z(), segments)
                                       : SphereMesh(p.dims.x(), rings, segments);
    TransformMeshInPlace(p.X_WP, &shell);
    shells.push_back(std::move(shell));
    prims.push_back(p);
  }
  return MergeMeshes(shells);
}

TriangleMesh GenerateConvexHull(Rng& rng) {
  for (int attempt = 0; attempt < 8; ++attempt) {
    const Vec3 half(LogUniform(rng, 0.02, 0.1), LogUniform(rng, 0.02, 0.1),
                    LogUniform(rng, 0.02, 0.1));
    const int n = UniformInt(rng, 8, 30);
    Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor> points(n, 3);
    for (int i = 0; i < n; ++i) {
      Vec3 dir;
      do {
        dir = Vec3(rng.Normal(), rng.Normal(), rng.Normal());
      } while (dir.norm() < 1e-6);
      // Radii in [0.6, 1]: points near the surface give fuller hulls.
      const Vec3 p = dir.normalized() * rng.Uniform(0.6, 1.0);
      points.row(i) = p.cwiseProduct(half).transpose();
    }
    absl::StatusOr<TriangleMesh> hull = ComputeConvexHull(points);
    if (hull.ok() && !hull->empty()) return CompactMesh(*hull);
  }
  // Practically unreachable (random points are never coplanar); keep the
  // contract of always returning a closed shell.
  return MakeBoxMesh(Vec3(0.05, 0.04, 0.03));
}

}  // namespace

TriangleMesh RevolveProfile(const std::vector<Vec2>& profile_rz, int segments) {
  SCN_CHECK(profile_rz.size() >= 3);
  SCN_CHECK(segments >= 3);
  SCN_CHECK(profile_rz.front().x() == 0.0 && profile_rz.back().x() == 0.0);
  std::vector<double> cos_t(segments), sin_t(segments);
  for (int j = 0; j < segments; ++j) {
    const double t = 2 * M_PI * j / segments;
    cos_t[j] = std::cos(t);
    sin_t[j] = std::sin(t);
  }
  std::vector<std::vector<Vec3>> rings;
  rings.reserve(profile_rz.size() - 2);
  for (size_t i = 1; i + 1 < profile_rz.size(); ++i) {
    const double r = profile_rz[i].x(), z = profile_rz[i].y();
    SCN_CHECK(r > 0.0);
    std::vector<Vec3> ring(segments);
    for (int j = 0; j < segments; ++j) ring[j] = Vec3(r * cos_t[j], r * sin_t[j], z);
    rings.push_back(std::move(ring));
  }
  MeshBuilder builder;
  builder.AddRings(rings, Vec3(0, 0, profile_rz.front().y()), Vec3(0, 0, profile_rz.back().y()),
                   /*closed_loop=*/false);
  return builder.Build();
}

TriangleMesh SweepTube(const std::vector<Vec3>& centerline, double radius, int sides,
                       bool closed_loop) {
  const int n = static_cast<int>(centerline.size());
  SCN_CHECK(n >= (closed_loop ? 3 : 2));
  SCN_CHECK(sides >= 3 && radius > 0);
  std::vector<Vec3> tangents(n);
  for (int i = 0; i < n; ++i) {
    const int prev = closed_loop ? (i + n - 1) % n : std::max(i - 1, 0);
    const int next = closed_loop ? (i + 1) % n : std::min(i + 1, n - 1);
    tangents[i] = (centerline[next] - centerline[prev]).normalized();
  }
  // First normal: perpendicular to the tangent, built from the axis least
  // aligned with it; later ones by projection (parallel transport).
  Eigen::Index axis = 0;
  tangents[0].cwiseAbs().minCoeff(&axis);
  Vec3 normal = tangents[0].cross(Vec3::Unit(axis)).normalized();
  std::vector<std::vector<Vec3>> rings(n, std::vector<Vec3>(sides));
  for (int i = 0; i < n; ++i) {
    const Vec3& t = tangents[i];
    normal = (normal - normal.dot(t) * t).normalized();
    const Vec3 binormal = t.cross(normal);  // (t, normal, binormal) right-handed
    for (int j = 0; j < sides; ++j) {
      const double a = 2 * M_PI * j / sides;
      rings[i][j] = centerline[i] + radius * (std::cos(a) * normal + std::sin(a) * binormal);
    }
  }
  MeshBuilder builder;
  if (closed_loop) {
    builder.AddRings(rings, std::nullopt, std::nullopt, /*closed_loop=*/true);
  } else {
    builder.AddRings(rings, centerline.front(), centerline.back(), /*closed_loop=*/false);
  }
  return builder.Build();
}

TriangleMesh MakeBoxMesh(const Vec3& size) {
  TriangleMesh mesh;
  mesh.vertices.resize(8, 3);
  // Vertex index bits: 1 -> +x, 2 -> +y, 4 -> +z.
  for (int i = 0; i < 8; ++i) {
    mesh.vertices.row(i) << (i & 1 ? 0.5 : -0.5) * size.x(), (i & 2 ? 0.5 : -0.5) * size.y(),
        (i & 4 ? 0.5 : -0.5) * size.z();
  }
  mesh.faces.resize(12, 3);
  mesh.faces << 0, 2, 3, 0, 3, 1,  // -z
      4, 5, 7, 4, 7, 6,            // +z
      0, 1, 5, 0, 5, 4,            // -y
      2, 7, 3, 2, 6, 7,            // +y
      0, 4, 6, 0, 6, 2,            // -x
      1, 3, 7, 1, 7, 5;            // +x
  return mesh;
}

TriangleMesh MergeMeshes(const std::vector<TriangleMesh>& meshes) {
  Eigen::Index nv = 0, nf = 0;
  for (const TriangleMesh& m : meshes) {
    nv += m.num_vertices();
    nf += m.num_faces();
  }
  TriangleMesh out;
  out.vertices.resize(nv, 3);
  out.faces.resize(nf, 3);
  Eigen::Index v = 0, f = 0;
  for (const TriangleMesh& m : meshes) {
    out.vertices.middleRows(v, m.num_vertices()) = m.vertices;
    out.faces.middleRows(f, m.num_faces()) = m.faces.array() + static_cast<int32_t>(v);
    v += m.num_vertices();
    f += m.num_faces();
  }
  return out;
}

TriangleMesh GenerateShapeMesh(ShapeCategory category, Rng& rng) {
  TriangleMesh mesh;
  switch (category) {
    case ShapeCategory::kBox:
      mesh = GenerateBox(rng);
      break;
    case ShapeCategory::kCylinder:
      mesh = GenerateCylinder(rng);
      break;
    case ShapeCategory::kBowl:
      mesh = GenerateBowl(rng);
      break;
    case ShapeCategory::kMug:
      mesh = GenerateMug(rng);
      break;
    case ShapeCategory::kBottle:
      mesh = GenerateBottle(rng);
      break;
    case ShapeCategory::kSuperquadric:
      mesh = GenerateSuperquadric(rng);
      break;
    case ShapeCategory::kUnion:
      mesh = GenerateUnion(rng);
      break;
    case ShapeCategory::kConvexHull:
      mesh = GenerateConvexHull(rng);
      break;
    case ShapeCategory::kUser:
    case ShapeCategory::kRobot:
      SCN_CHECK(false && "GenerateShapeMesh: user and robot shapes are not procedural");
  }
  FitToTable(&mesh);
  return mesh;
}

const char* CategoryName(ShapeCategory category) {
  switch (category) {
    case ShapeCategory::kBox:
      return "box";
    case ShapeCategory::kCylinder:
      return "cylinder";
    case ShapeCategory::kBowl:
      return "bowl";
    case ShapeCategory::kMug:
      return "mug";
    case ShapeCategory::kBottle:
      return "bottle";
    case ShapeCategory::kSuperquadric:
      return "superquadric";
    case ShapeCategory::kUnion:
      return "union";
    case ShapeCategory::kConvexHull:
      return "convex_hull";
    case ShapeCategory::kUser:
      return "user";
    case ShapeCategory::kRobot:
      return "robot";
  }
  return "unknown";
}

absl::StatusOr<ShapeCategory> CategoryFromName(const std::string& name) {
  for (int i = 0; i <= static_cast<int>(ShapeCategory::kUser); ++i) {
    const auto category = static_cast<ShapeCategory>(i);
    if (name == CategoryName(category)) return category;
  }
  return absl::InvalidArgumentError(absl::StrFormat(
      "unknown shape category '%s' (expected box, cylinder, bowl, mug, bottle, superquadric, "
      "union, convex_hull or user)",
      name));
}

}  // namespace scn
