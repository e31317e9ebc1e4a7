#include "core/geometry/mesh_properties.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/common/random.h"
#include "core/geometry/pose.h"

namespace scn {
namespace {

using Points = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;

// Winds every face of a convex solid so its normal points away from `center`.
void OrientOutward(const Vec3& center, TriangleMesh* m) {
  for (int64_t f = 0; f < m->num_faces(); ++f) {
    const Vec3 a = m->vertices.row(m->faces(f, 0)).transpose();
    const Vec3 b = m->vertices.row(m->faces(f, 1)).transpose();
    const Vec3 c = m->vertices.row(m->faces(f, 2)).transpose();
    if ((b - a).cross(c - a).dot((a + b + c) / 3.0 - center) < 0) {
      std::swap(m->faces(f, 1), m->faces(f, 2));
    }
  }
}

TriangleMesh MakeBox(const Vec3& lo, const Vec3& hi) {
  TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int v = 0; v < 8; ++v) {
    m.vertices.row(v) << (v & 1 ? hi.x() : lo.x()), (v & 2 ? hi.y() : lo.y()),
        (v & 4 ? hi.z() : lo.z());
  }
  const int quads[6][4] = {{0, 2, 6, 4}, {1, 5, 7, 3}, {0, 4, 5, 1},
                           {2, 3, 7, 6}, {0, 1, 3, 2}, {4, 6, 7, 5}};
  m.faces.resize(12, 3);
  for (int q = 0; q < 6; ++q) {
    m.faces.row(2 * q) << quads[q][0], quads[q][1], quads[q][2];
    m.faces.row(2 * q + 1) << quads[q][0], quads[q][2], quads[q][3];
  }
  OrientOutward(0.5 * (lo + hi), &m);
  return m;
}

// A closed cylinder about the z axis, base at z = 0, approximated by a
// regular polygon with `segments` sides inscribed in the circle.
TriangleMesh MakeCylinder(double radius, double height, int segments) {
  TriangleMesh m;
  m.vertices.resize(2 * segments + 2, 3);
  for (int i = 0; i < segments; ++i) {
    const double a = 2.0 * M_PI * i / segments;
    m.vertices.row(i) << radius * std::cos(a), radius * std::sin(a), 0.0;
    m.vertices.row(segments + i) << radius * std::cos(a), radius * std::sin(a), height;
  }
  const int bottom = 2 * segments, top = 2 * segments + 1;
  m.vertices.row(bottom) << 0, 0, 0;
  m.vertices.row(top) << 0, 0, height;
  m.faces.resize(4 * segments, 3);
  for (int i = 0; i < segments; ++i) {
    const int j = (i + 1) % segments;
    m.faces.row(4 * i + 0) << i, j, segments + j;
    m.faces.row(4 * i + 1) << i, segments + j, segments + i;
    m.faces.row(4 * i + 2) << bottom, j, i;
    m.faces.row(4 * i + 3) << top, segments + i, segments + j;
  }
  OrientOutward(Vec3(0, 0, height / 2), &m);
  return m;
}

// Solid angle of an a x b rectangle seen from distance d above its centre.
double RectangleSolidAngle(double a, double b, double d) {
  return 4.0 * std::asin(a * b / std::sqrt((a * a + 4 * d * d) * (b * b + 4 * d * d)));
}

// Solid angle of a disc of radius r seen from distance d on its axis.
double DiscSolidAngle(double r, double d) { return 2.0 * M_PI * (1.0 - d / std::hypot(d, r)); }

// The outward normal, in the object frame, of the face a pose rests on.
Vec3 RestingNormal(const StablePose& pose) {
  return pose.X_TO.linear().transpose() * -Vec3::UnitZ();
}

// Checks a pose: a rotation, the mesh on z >= 0 touching z = 0, the centre
// of mass above the origin and strictly inside the support polygon.
void ExpectValidRestingPose(const TriangleMesh& mesh, const StablePose& pose) {
  EXPECT_TRUE(ValidateRotation(pose.X_TO.linear(), 1e-12).ok());
  const TriangleMesh placed = TransformMesh(pose.X_TO, mesh);
  const Aabb box = ComputeBounds(placed);
  EXPECT_NEAR(box.min.z(), 0.0, 1e-12);
  const Vec3 com_T = pose.X_TO * ComputeCenterOfMass(mesh);
  EXPECT_NEAR(com_T.x(), 0.0, 1e-12);
  EXPECT_NEAR(com_T.y(), 0.0, 1e-12);
  EXPECT_GT(com_T.z(), 0.0);
  // The support polygon is the 2-d convex hull (monotone chain) of the
  // vertices on the table; the origin must be strictly left of every edge.
  std::vector<Eigen::Vector2d> contact;
  for (int64_t i = 0; i < placed.num_vertices(); ++i) {
    if (std::abs(placed.vertices(i, 2)) < 1e-9) {
      contact.emplace_back(placed.vertices(i, 0), placed.vertices(i, 1));
    }
  }
  ASSERT_GE(contact.size(), 3u);
  std::sort(contact.begin(), contact.end(), [](const Eigen::Vector2d& a, const Eigen::Vector2d& b) {
    return a.x() < b.x() || (a.x() == b.x() && a.y() < b.y());
  });
  const auto cross = [](const Eigen::Vector2d& o, const Eigen::Vector2d& a,
                        const Eigen::Vector2d& b) {
    return (a.x() - o.x()) * (b.y() - o.y()) - (a.y() - o.y()) * (b.x() - o.x());
  };
  std::vector<Eigen::Vector2d> hull(2 * contact.size());
  size_t k = 0;
  for (size_t i = 0; i < contact.size(); ++i) {
    while (k >= 2 && cross(hull[k - 2], hull[k - 1], contact[i]) <= 1e-15) --k;
    hull[k++] = contact[i];
  }
  for (size_t i = contact.size() - 1, t = k + 1; i-- > 0;) {
    while (k >= t && cross(hull[k - 2], hull[k - 1], contact[i]) <= 1e-15) --k;
    hull[k++] = contact[i];
  }
  hull.resize(k - 1);
  ASSERT_GE(hull.size(), 3u);
  for (size_t i = 0; i < hull.size(); ++i) {
    EXPECT_GT(cross(hull[i], hull[(i + 1) % hull.size()], Eigen::Vector2d::Zero()), 1e-12)
        << "centre of mass not strictly inside the support polygon";
  }
}

// ---------------------------------------------------------------------------
// Mass properties.

TEST(MeshPropertiesTest, UnitCube) {
  const TriangleMesh cube = MakeBox(Vec3::Zero(), Vec3::Ones());
  EXPECT_NEAR(ComputeVolume(cube), 1.0, 1e-14);
  EXPECT_LT((ComputeCenterOfMass(cube) - Vec3::Constant(0.5)).norm(), 1e-14);
  EXPECT_NEAR(ComputeSurfaceArea(cube), 6.0, 1e-14);
  const Aabb box = ComputeBounds(cube);
  EXPECT_EQ(box.min, Vec3::Zero());
  EXPECT_EQ(box.max, Vec3::Ones());
}

TEST(MeshPropertiesTest, OffsetBox) {
  const Vec3 lo(100.0, -3.0, 10.0), hi(101.0, -1.0, 13.0);
  const TriangleMesh box = MakeBox(lo, hi);
  EXPECT_NEAR(ComputeVolume(box), 6.0, 1e-10);
  EXPECT_LT((ComputeCenterOfMass(box) - Vec3(100.5, -2.0, 11.5)).norm(), 1e-10);
  EXPECT_NEAR(ComputeSurfaceArea(box), 22.0, 1e-10);
  const Aabb bounds = ComputeBounds(box);
  EXPECT_EQ(bounds.min, lo);
  EXPECT_EQ(bounds.max, hi);
  EXPECT_LT((bounds.center() - Vec3(100.5, -2.0, 11.5)).norm(), 1e-12);

  // Inward faces: negative volume, same centre of mass.
  TriangleMesh inverted = box;
  inverted.faces.col(1).swap(inverted.faces.col(2));
  EXPECT_NEAR(ComputeVolume(inverted), -6.0, 1e-10);
  EXPECT_LT((ComputeCenterOfMass(inverted) - Vec3(100.5, -2.0, 11.5)).norm(), 1e-10);
}

TEST(MeshPropertiesTest, TwoShellsAndRotation) {
  const TriangleMesh a = MakeBox(Vec3::Zero(), Vec3::Ones());
  const TriangleMesh b = MakeBox(Vec3(3, 0, 0), Vec3(4, 2, 1));
  TriangleMesh both;
  both.vertices.resize(16, 3);
  both.vertices << a.vertices, b.vertices;
  both.faces.resize(24, 3);
  both.faces << a.faces, (b.faces.array() + 8).matrix();
  EXPECT_NEAR(ComputeVolume(both), 3.0, 1e-12);
  // (1 * 0.5 + 2 * 3.5) / 3 in x.
  EXPECT_LT((ComputeCenterOfMass(both) - Vec3(2.5, (0.5 + 2.0) / 3.0, 0.5)).norm(), 1e-12);

  const Pose X = PoseFromXyzRpy(Vec3(0.3, -2, 5), Vec3(0.4, -0.2, 1.1));
  const TriangleMesh moved = TransformMesh(X, both);
  EXPECT_NEAR(ComputeVolume(moved), 3.0, 1e-12);
  EXPECT_LT((ComputeCenterOfMass(moved) - X * ComputeCenterOfMass(both)).norm(), 1e-12);
  EXPECT_NEAR(ComputeSurfaceArea(moved), ComputeSurfaceArea(both), 1e-12);
}

TEST(MeshPropertiesTest, CylinderVolume) {
  const int n = 64;
  const TriangleMesh cyl = MakeCylinder(0.1, 0.05, n);
  const double polygon_area = 0.5 * n * 0.01 * std::sin(2 * M_PI / n);
  EXPECT_NEAR(ComputeVolume(cyl), polygon_area * 0.05, 1e-15);
  EXPECT_LT((ComputeCenterOfMass(cyl) - Vec3(0, 0, 0.025)).norm(), 1e-14);
}

TEST(MeshPropertiesTest, EmptyMeshAndCloudBounds) {
  const TriangleMesh empty;
  EXPECT_EQ(ComputeVolume(empty), 0.0);
  EXPECT_EQ(ComputeSurfaceArea(empty), 0.0);
  EXPECT_EQ(ComputeCenterOfMass(empty), Vec3::Zero());
  PointCloud cloud(3, 3);
  cloud << 1, 2, 3, -1, 5, 0, 0.5, -4, 2;
  const Aabb box = ComputeBounds(cloud);
  EXPECT_EQ(box.min, Vec3(-1, -4, 0));
  EXPECT_EQ(box.max, Vec3(1, 5, 3));
  EXPECT_EQ(ComputeBounds(PointCloud(0, 3)).extent(), Vec3::Zero());
}

TEST(MeshPropertiesTest, OpenMeshCenterOfMassFallsBackToSurface) {
  TriangleMesh square;
  square.vertices.resize(4, 3);
  square.vertices << 0, 0, 0, 2, 0, 0, 2, 2, 0, 0, 2, 0;
  square.faces.resize(2, 3);
  square.faces << 0, 1, 2, 0, 2, 3;
  EXPECT_NEAR(ComputeVolume(square), 0.0, 1e-15);
  EXPECT_LT((ComputeCenterOfMass(square) - Vec3(1, 1, 0)).norm(), 1e-12);
}

// ---------------------------------------------------------------------------
// Convex hull.

TEST(MeshPropertiesTest, ConvexHullOfCubeWithInteriorPoints) {
  Rng rng(5);
  Points points(8 + 200, 3);
  for (int v = 0; v < 8; ++v) points.row(v) << (v & 1), (v >> 1) & 1, (v >> 2) & 1;
  for (int i = 8; i < points.rows(); ++i) {
    points.row(i) << rng.Uniform(0.01, 0.99), rng.Uniform(0.01, 0.99), rng.Uniform(0.01, 0.99);
  }
  // Shuffle so the corners are not first.
  for (int i = points.rows() - 1; i > 0; --i) {
    const int j = static_cast<int>(rng.UniformInt(0, i));
    const Eigen::RowVector3d tmp = points.row(i);
    points.row(i) = points.row(j);
    points.row(j) = tmp;
  }
  testing::internal::CaptureStderr();
  const absl::StatusOr<TriangleMesh> hull = ComputeConvexHull(points);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");
  ASSERT_TRUE(hull.ok()) << hull.status();
  EXPECT_EQ(hull->num_faces(), 12);
  EXPECT_EQ(hull->num_vertices(), 8);
  EXPECT_NEAR(ComputeVolume(*hull), 1.0, 1e-12);
  EXPECT_NEAR(ComputeSurfaceArea(*hull), 6.0, 1e-12);
  const Vec3 center = Vec3::Constant(0.5);
  for (int64_t f = 0; f < hull->num_faces(); ++f) {
    const Vec3 a = hull->vertices.row(hull->faces(f, 0)).transpose();
    const Vec3 b = hull->vertices.row(hull->faces(f, 1)).transpose();
    const Vec3 c = hull->vertices.row(hull->faces(f, 2)).transpose();
    const Vec3 n = (b - a).cross(c - a);
    EXPECT_NEAR(n.norm(), 1.0, 1e-12);  // half a unit square, doubled
    EXPECT_GT(n.dot((a + b + c) / 3.0 - center), 0.0) << "face " << f << " points inward";
  }
  for (int64_t v = 0; v < hull->num_vertices(); ++v) {
    for (int c = 0; c < 3; ++c) {
      EXPECT_TRUE(hull->vertices(v, c) == 0.0 || hull->vertices(v, c) == 1.0);
    }
  }
}

TEST(MeshPropertiesTest, ConvexHullOfMeshIsOutwardAndContainsIt) {
  const TriangleMesh cyl = MakeCylinder(0.1, 0.3, 32);
  const absl::StatusOr<TriangleMesh> hull = ComputeConvexHull(cyl);
  ASSERT_TRUE(hull.ok()) << hull.status();
  EXPECT_NEAR(ComputeVolume(*hull), ComputeVolume(cyl), 1e-12);
  EXPECT_NEAR(ComputeSurfaceArea(*hull), ComputeSurfaceArea(cyl), 1e-12);
}

TEST(MeshPropertiesTest, ConvexHullRejectsDegenerateInput) {
  testing::internal::CaptureStderr();
  Points three(3, 3);
  three << 0, 0, 0, 1, 0, 0, 0, 1, 0;
  EXPECT_EQ(ComputeConvexHull(three).status().code(), absl::StatusCode::kInvalidArgument);

  Rng rng(9);
  Points flat(20, 3);
  for (int i = 0; i < flat.rows(); ++i) flat.row(i) << rng.Uniform(), rng.Uniform(), 0.25;
  const absl::Status s = ComputeConvexHull(flat).status();
  EXPECT_EQ(s.code(), absl::StatusCode::kInvalidArgument) << s;

  Points same = Points::Ones(10, 3);
  EXPECT_EQ(ComputeConvexHull(same).status().code(), absl::StatusCode::kInvalidArgument);

  Points nan = Points::Random(10, 3);
  nan(4, 1) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(ComputeConvexHull(nan).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(testing::internal::GetCapturedStderr(), "");  // qhull stays quiet
}

// ---------------------------------------------------------------------------
// Stable poses.

TEST(MeshPropertiesTest, StablePosesOfBox) {
  // 0.1 x 0.2 x 0.3, off the origin.
  const TriangleMesh box = MakeBox(Vec3(0.5, -1.0, 0.2), Vec3(0.6, -0.8, 0.5));
  const absl::StatusOr<std::vector<StablePose>> poses = ComputeStablePoses(box);
  ASSERT_TRUE(poses.ok()) << poses.status();
  ASSERT_EQ(poses->size(), 6u);
  double total = 0;
  for (const StablePose& p : *poses) total += p.probability;
  EXPECT_NEAR(total, 1.0, 1e-12);

  // Opposite faces pair up; the largest face (normal +-x, 0.2 x 0.3) is the
  // most likely, then +-y (0.1 x 0.3), then +-z (0.1 x 0.2).
  const double expected[3] = {RectangleSolidAngle(0.2, 0.3, 0.05) / (4 * M_PI),
                              RectangleSolidAngle(0.1, 0.3, 0.1) / (4 * M_PI),
                              RectangleSolidAngle(0.1, 0.2, 0.15) / (4 * M_PI)};
  EXPECT_NEAR(2 * (expected[0] + expected[1] + expected[2]), 1.0, 1e-12);
  for (int pair = 0; pair < 3; ++pair) {
    const StablePose& a = (*poses)[2 * pair];
    const StablePose& b = (*poses)[2 * pair + 1];
    EXPECT_NEAR(a.probability, expected[pair], 1e-12);
    EXPECT_NEAR(b.probability, expected[pair], 1e-12);
    const Vec3 na = RestingNormal(a), nb = RestingNormal(b);
    EXPECT_NEAR(std::abs(na[pair]), 1.0, 1e-12);
    EXPECT_NEAR((na + nb).norm(), 0.0, 1e-12);  // opposite faces
  }
  EXPECT_GT((*poses)[1].probability, (*poses)[2].probability);
  EXPECT_GT((*poses)[3].probability, (*poses)[4].probability);

  const double half_extent[3] = {0.05, 0.1, 0.15};
  for (int i = 0; i < 6; ++i) {
    SCOPED_TRACE(i);
    ExpectValidRestingPose(box, (*poses)[i]);
    const Vec3 com_T = (*poses)[i].X_TO * ComputeCenterOfMass(box);
    EXPECT_LT((com_T - Vec3(0, 0, half_extent[i / 2])).norm(), 1e-12);
  }
}

TEST(MeshPropertiesTest, StablePosesMinProbability) {
  const TriangleMesh box = MakeBox(Vec3::Zero(), Vec3(0.1, 0.2, 0.3));
  const absl::StatusOr<std::vector<StablePose>> all = ComputeStablePoses(box);
  ASSERT_TRUE(all.ok()) << all.status();
  ASSERT_EQ(all->size(), 6u);
  const double cut = 0.5 * ((*all)[3].probability + (*all)[4].probability);
  const absl::StatusOr<std::vector<StablePose>> some = ComputeStablePoses(box, cut);
  ASSERT_TRUE(some.ok()) << some.status();
  ASSERT_EQ(some->size(), 4u);
  const double kept =
      (*all)[0].probability + (*all)[1].probability + (*all)[2].probability + (*all)[3].probability;
  double total = 0;
  for (int i = 0; i < 4; ++i) {
    EXPECT_NEAR((*some)[i].probability, (*all)[i].probability / kept, 1e-12);
    total += (*some)[i].probability;
  }
  EXPECT_NEAR(total, 1.0, 1e-12);
  EXPECT_EQ(ComputeStablePoses(box, 2.0).status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(ComputeStablePoses(box, std::nan("")).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(MeshPropertiesTest, StablePosesOfShortWideCylinder) {
  const double r = 0.1, h = 0.05;
  const int n = 64;
  const TriangleMesh cyl = MakeCylinder(r, h, n);
  const absl::StatusOr<std::vector<StablePose>> poses = ComputeStablePoses(cyl);
  ASSERT_TRUE(poses.ok()) << poses.status();
  // Both caps and every side facet (the centre of mass projects onto the
  // middle of each side rectangle).
  ASSERT_EQ(poses->size(), static_cast<size_t>(n + 2));
  EXPECT_NEAR(std::abs(RestingNormal((*poses)[0]).z()), 1.0, 1e-12);
  EXPECT_NEAR(std::abs(RestingNormal((*poses)[1]).z()), 1.0, 1e-12);
  const double caps = (*poses)[0].probability + (*poses)[1].probability;
  EXPECT_NEAR((*poses)[0].probability, (*poses)[1].probability, 1e-12);
  // The 64-gon lies between its inscribed and circumscribed circles.
  const double lo = 2 * DiscSolidAngle(r * std::cos(M_PI / n), h / 2) / (4 * M_PI);
  const double hi = 2 * DiscSolidAngle(r, h / 2) / (4 * M_PI);
  EXPECT_GT(caps, lo);
  EXPECT_LT(caps, hi);
  EXPECT_GT(caps, 0.75);  // about 0.757 for this aspect ratio
  // The sides share the rest equally.
  for (int i = 2; i < n + 2; ++i) {
    EXPECT_NEAR((*poses)[i].probability, (1 - caps) / n, 1e-12);
    EXPECT_NEAR(RestingNormal((*poses)[i]).z(), 0.0, 1e-12);
  }
  for (size_t i = 0; i < poses->size(); i += 7) {
    SCOPED_TRACE(i);
    ExpectValidRestingPose(cyl, (*poses)[i]);
  }
  // A flatter one: the caps take more than 80%.
  const absl::StatusOr<std::vector<StablePose>> flat = ComputeStablePoses(MakeCylinder(r, 0.03, n));
  ASSERT_TRUE(flat.ok()) << flat.status();
  EXPECT_GT((*flat)[0].probability + (*flat)[1].probability, 0.8);
}

TEST(MeshPropertiesTest, StablePosesSkipFacetsTheCentreOfMassMisses) {
  // A leaning tetrahedron: its centre of mass (1, 1, 0.025) projects
  // outside the base triangle, so the base is not a resting face.
  TriangleMesh tet;
  tet.vertices.resize(4, 3);
  tet.vertices << 0, 0, 0, 1, 0, 0, 0, 1, 0, 3, 3, 0.1;
  tet.faces.resize(4, 3);
  tet.faces << 0, 2, 1, 0, 1, 3, 1, 2, 3, 2, 0, 3;
  OrientOutward(tet.vertices.colwise().mean().transpose(), &tet);
  ASSERT_GT(ComputeVolume(tet), 0);
  const absl::StatusOr<std::vector<StablePose>> poses = ComputeStablePoses(tet);
  ASSERT_TRUE(poses.ok()) << poses.status();
  ASSERT_GE(poses->size(), 1u);
  ASSERT_LT(poses->size(), 4u);
  for (const StablePose& p : *poses) {
    EXPECT_LT(RestingNormal(p).dot(-Vec3::UnitZ()), 1 - 1e-9);  // not the base
    ExpectValidRestingPose(tet, p);
  }
  for (size_t i = 1; i < poses->size(); ++i) {
    EXPECT_GE((*poses)[i - 1].probability, (*poses)[i].probability);
  }
}

TEST(MeshPropertiesTest, StablePosesRejectBadMeshes) {
  EXPECT_EQ(ComputeStablePoses(TriangleMesh()).status().code(), absl::StatusCode::kInvalidArgument);
  TriangleMesh flat;
  flat.vertices.resize(4, 3);
  flat.vertices << 0, 0, 0, 1, 0, 0, 1, 1, 0, 0, 1, 0;
  flat.faces.resize(2, 3);
  flat.faces << 0, 1, 2, 0, 2, 3;
  EXPECT_EQ(ComputeStablePoses(flat).status().code(), absl::StatusCode::kInvalidArgument);
  TriangleMesh bad = MakeBox(Vec3::Zero(), Vec3::Ones());
  bad.faces(0, 0) = 99;
  EXPECT_EQ(ComputeStablePoses(bad).status().code(), absl::StatusCode::kInvalidArgument);
}

// ---------------------------------------------------------------------------
// Surface sampling.

TEST(MeshPropertiesTest, SampleSurfacePoints) {
  const TriangleMesh box = MakeBox(Vec3::Zero(), Vec3(1, 2, 3));
  const int n = 30000;
  const PointCloud a = SampleSurfacePoints(box, n, 42);
  const PointCloud b = SampleSurfacePoints(box, n, 42);
  const PointCloud c = SampleSurfacePoints(box, n, 43);
  ASSERT_EQ(a.rows(), n);
  EXPECT_EQ(a, b);
  EXPECT_NE(a, c);
  // Every point is on the surface; count those on each pair of faces.
  const Vec3 hi(1, 2, 3);
  int on[3] = {0, 0, 0};
  for (int i = 0; i < n; ++i) {
    const Vec3 p = a.row(i).cast<double>().transpose();
    int on_face = -1;
    for (int k = 0; k < 3; ++k) {
      EXPECT_GE(p[k], -1e-6);
      EXPECT_LE(p[k], hi[k] + 1e-6);
      if (std::abs(p[k]) < 1e-6 || std::abs(p[k] - hi[k]) < 1e-6) on_face = k;
    }
    ASSERT_GE(on_face, 0) << p.transpose();
    ++on[on_face];
  }
  // Area weighted: faces normal to x have area 6 of 22, y 3 of 22, z 2 of 22
  // (times two); the binomial standard deviation is under 0.003.
  EXPECT_NEAR(on[0] / double(n), 12.0 / 22.0, 0.015);
  EXPECT_NEAR(on[1] / double(n), 6.0 / 22.0, 0.015);
  EXPECT_NEAR(on[2] / double(n), 4.0 / 22.0, 0.015);

  EXPECT_EQ(SampleSurfacePoints(box, 0, 1).rows(), 0);
  EXPECT_EQ(SampleSurfacePoints(TriangleMesh(), 10, 1).rows(), 0);
}

}  // namespace
}  // namespace scn
