#include "core/robot/link_geometry.h"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <limits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/mesh_properties.h"
#include "core/geometry/pose.h"

namespace scn::panda {
namespace {

constexpr int kCapsuleSegments = 24;

void Append(const TriangleMesh& part, TriangleMesh* mesh) {
  const int64_t nv = mesh->vertices.rows(), nf = mesh->faces.rows();
  mesh->vertices.conservativeResize(nv + part.vertices.rows(), 3);
  mesh->vertices.bottomRows(part.vertices.rows()) = part.vertices;
  mesh->faces.conservativeResize(nf + part.faces.rows(), 3);
  mesh->faces.bottomRows(part.faces.rows()) = part.faces.array() + static_cast<int32_t>(nv);
}

TriangleMesh TriangulatePrimitives(const LinkShape& shape) {
  TriangleMesh mesh;
  mesh.vertices.resize(0, 3);
  mesh.faces.resize(0, 3);
  for (const Capsule& c : shape.capsules) Append(TriangulateCapsule(c, kCapsuleSegments), &mesh);
  for (const Box& b : shape.boxes) Append(TriangulateBox(b), &mesh);
  return mesh;
}

std::vector<Box> FingerBoxes() {
  std::vector<Box> boxes;
  for (const BoxSpec& spec : kFingerBoxes) {
    Box box;
    box.X_LBx = PoseFromXyzRpy(Vec3(spec.center[0], spec.center[1], spec.center[2]),
                               Vec3(spec.rpy[0], spec.rpy[1], spec.rpy[2]));
    box.size = Vec3(spec.size[0], spec.size[1], spec.size[2]);
    boxes.push_back(box);
  }
  return boxes;
}

LinkShape BuiltInFinger(Link link) {
  LinkShape shape;
  shape.link = link;
  shape.boxes = FingerBoxes();
  shape.mesh_L = TriangulatePrimitives(shape);
  shape.source = "built-in";
  return shape;
}

// Depth below the true surface that a point on the triangulated surface may
// have: the chord sagitta around the axis plus along the caps.
double TriangulationDepth(const LinkShape& shape) {
  double depth = 0;
  for (const Capsule& c : shape.capsules) {
    depth = std::max(depth, 2.0 * c.radius * (1.0 - std::cos(M_PI / kCapsuleSegments)));
  }
  return depth + 1e-7;
}

// Finds `name`.{stl,obj,ply} in the search directories.
absl::StatusOr<std::string> FindMesh(const std::vector<std::string>& dirs, const std::string& name,
                                     std::vector<std::string>* searched) {
  for (const std::string& dir : dirs) {
    for (const char* ext : {".stl", ".STL", ".obj", ".ply"}) {
      const std::string path = (std::filesystem::path(dir) / (name + ext)).string();
      std::error_code ec;
      if (std::filesystem::is_regular_file(path, ec)) return path;
      searched->push_back(path);
    }
  }
  return absl::NotFoundError(absl::StrCat("no mesh for ", name));
}

}  // namespace

double SignedDistance(const Capsule& capsule, const Vec3& p_L) {
  const Vec3 d = capsule.p1_L - capsule.p0_L;
  const double len2 = d.squaredNorm();
  double t = len2 > 0 ? (p_L - capsule.p0_L).dot(d) / len2 : 0.0;
  t = std::clamp(t, 0.0, 1.0);
  return (p_L - (capsule.p0_L + t * d)).norm() - capsule.radius;
}

double SignedDistance(const Box& box, const Vec3& p_L) {
  const Vec3 p = box.X_LBx.inverse() * p_L;
  const Vec3 q = p.cwiseAbs() - 0.5 * box.size;
  const double outside = q.cwiseMax(0.0).norm();
  const double inside = std::min(q.maxCoeff(), 0.0);
  return outside + inside;
}

TriangleMesh TriangulateCapsule(const Capsule& capsule, int segments) {
  segments = std::max(segments, 3);
  const int rings_per_cap = std::max(1, segments / 4);
  Vec3 axis = capsule.p1_L - capsule.p0_L;
  const double length = axis.norm();
  axis = length > 1e-12 ? Vec3(axis / length) : Vec3::UnitZ();
  // Any orthonormal pair perpendicular to the axis, right-handed with it.
  const Vec3 helper = std::abs(axis.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
  const Vec3 e1 = axis.cross(helper).normalized();
  const Vec3 e2 = axis.cross(e1);
  const Vec3 centre = 0.5 * (capsule.p0_L + capsule.p1_L);
  const double h = 0.5 * length, r = capsule.radius;

  // Rings from the bottom cap up: (height along axis, ring radius).
  std::vector<std::pair<double, double>> rings;
  for (int k = rings_per_cap - 1; k >= 0; --k) {
    const double phi = 0.5 * M_PI * k / rings_per_cap;
    rings.emplace_back(-h - r * std::sin(phi), r * std::cos(phi));
  }
  for (int k = 0; k < rings_per_cap; ++k) {
    const double phi = 0.5 * M_PI * k / rings_per_cap;
    rings.emplace_back(h + r * std::sin(phi), r * std::cos(phi));
  }
  const int num_rings = static_cast<int>(rings.size());
  TriangleMesh mesh;
  mesh.vertices.resize(num_rings * segments + 2, 3);
  for (int a = 0; a < num_rings; ++a) {
    for (int j = 0; j < segments; ++j) {
      const double theta = 2.0 * M_PI * j / segments;
      mesh.vertices.row(a * segments + j) =
          (centre + rings[a].second * (std::cos(theta) * e1 + std::sin(theta) * e2) +
           rings[a].first * axis)
              .transpose();
    }
  }
  const int bottom = num_rings * segments, top = bottom + 1;
  mesh.vertices.row(bottom) = (centre - (h + r) * axis).transpose();
  mesh.vertices.row(top) = (centre + (h + r) * axis).transpose();

  mesh.faces.resize(2 * segments * (num_rings - 1) + 2 * segments, 3);
  int f = 0;
  for (int a = 0; a + 1 < num_rings; ++a) {
    for (int j = 0; j < segments; ++j) {
      const int jn = (j + 1) % segments;
      const int v00 = a * segments + j, v01 = a * segments + jn;
      const int v10 = (a + 1) * segments + j, v11 = (a + 1) * segments + jn;
      mesh.faces.row(f++) << v00, v01, v11;
      mesh.faces.row(f++) << v00, v11, v10;
    }
  }
  const int last = (num_rings - 1) * segments;
  for (int j = 0; j < segments; ++j) {
    const int jn = (j + 1) % segments;
    mesh.faces.row(f++) << bottom, jn, j;
    mesh.faces.row(f++) << top, last + j, last + jn;
  }
  return mesh;
}

TriangleMesh TriangulateBox(const Box& box) {
  TriangleMesh mesh;
  mesh.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    const Vec3 corner(((i & 1) ? 0.5 : -0.5) * box.size.x(), ((i & 2) ? 0.5 : -0.5) * box.size.y(),
                      ((i & 4) ? 0.5 : -0.5) * box.size.z());
    mesh.vertices.row(i) = (box.X_LBx * corner).transpose();
  }
  // Quads as corner bit patterns, each ordered counter-clockwise seen from
  // outside the box.
  static constexpr int kQuads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                                       {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  mesh.faces.resize(12, 3);
  for (int q = 0; q < 6; ++q) {
    mesh.faces.row(2 * q) << kQuads[q][0], kQuads[q][1], kQuads[q][2];
    mesh.faces.row(2 * q + 1) << kQuads[q][0], kQuads[q][2], kQuads[q][3];
  }
  return mesh;
}

double LinkShape::PrimitiveSignedDistance(const Vec3& p_L) const {
  double d = std::numeric_limits<double>::infinity();
  for (const Capsule& c : capsules) d = std::min(d, SignedDistance(c, p_L));
  for (const Box& b : boxes) d = std::min(d, SignedDistance(b, p_L));
  return d;
}

LinkCollisionModel LinkCollisionModel::BuiltIn() {
  LinkCollisionModel model;
  for (int l = 0; l < kNumLinks; ++l) model.links_[l].link = static_cast<Link>(l);
  for (const SegmentCapsuleSpec& spec : kLinkCollisionCapsules) {
    Capsule c;
    c.p0_L = Vec3(spec.p0[0], spec.p0[1], spec.p0[2]);
    c.p1_L = Vec3(spec.p1[0], spec.p1[1], spec.p1[2]);
    c.radius = spec.radius;
    model.links_[static_cast<int>(spec.link)].capsules.push_back(c);
  }
  model.links_[static_cast<int>(Link::kLeftFinger)] = BuiltInFinger(Link::kLeftFinger);
  model.links_[static_cast<int>(Link::kRightFinger)] = BuiltInFinger(Link::kRightFinger);
  for (LinkShape& shape : model.links_) {
    SCN_CHECK(shape.has_primitives());
    shape.mesh_L = TriangulatePrimitives(shape);
    shape.source = "built-in";
  }
  return model;
}

absl::StatusOr<LinkCollisionModel> LinkCollisionModel::LoadMeshDirectory(const std::string& dir) {
  std::error_code ec;
  if (!std::filesystem::is_directory(dir, ec)) {
    return absl::NotFoundError(absl::StrCat("LoadMeshDirectory: not a directory: ", dir));
  }
  const std::vector<std::string> dirs = {
      dir, (std::filesystem::path(dir) / "collision").string(),
      (std::filesystem::path(dir) / "meshes" / "collision").string()};
  LinkCollisionModel model;
  model.from_meshes_ = true;
  auto load = [&dirs](const std::string& name, Link link) -> absl::StatusOr<LinkShape> {
    std::vector<std::string> searched;
    auto path = FindMesh(dirs, name, &searched);
    if (!path.ok()) {
      return absl::NotFoundError(absl::StrCat("LoadMeshDirectory: no mesh for ", name,
                                              "; looked for ", absl::StrJoin(searched, ", ")));
    }
    auto mesh = LoadMesh(*path);
    if (!mesh.ok()) {
      return absl::Status(mesh.status().code(),
                          absl::StrCat("LoadMeshDirectory: ", name, ": ", mesh.status().message()));
    }
    if (mesh->empty()) {
      return absl::InvalidArgumentError(absl::StrCat("LoadMeshDirectory: empty mesh ", *path));
    }
    LinkShape shape;
    shape.link = link;
    shape.mesh_L = *std::move(mesh);
    shape.source = *path;
    return shape;
  };
  for (int l = 0; l <= static_cast<int>(Link::kHand); ++l) {
    const Link link = static_cast<Link>(l);
    SCN_ASSIGN_OR_RETURN(model.links_[l], load(LinkName(link), link));
  }
  std::vector<std::string> searched;
  if (FindMesh(dirs, "finger", &searched).ok()) {
    SCN_ASSIGN_OR_RETURN(LinkShape left, load("finger", Link::kLeftFinger));
    LinkShape right = left;
    right.link = Link::kRightFinger;
    model.links_[static_cast<int>(Link::kLeftFinger)] = std::move(left);
    model.links_[static_cast<int>(Link::kRightFinger)] = std::move(right);
  } else {
    model.links_[static_cast<int>(Link::kLeftFinger)] = BuiltInFinger(Link::kLeftFinger);
    model.links_[static_cast<int>(Link::kRightFinger)] = BuiltInFinger(Link::kRightFinger);
  }
  return model;
}

absl::StatusOr<LinkPointClouds> SampleLinkPointClouds(const LinkCollisionModel& model,
                                                      int points_per_link, uint64_t seed) {
  if (points_per_link < 1) {
    return absl::InvalidArgumentError(
        absl::StrCat("SampleLinkPointClouds: points_per_link must be >= 1, got ", points_per_link));
  }
  LinkPointClouds clouds;
  for (int k = 0; k < kNumLearnedLinks; ++k) {
    const Link link = kLearnedLinks[k];
    LinkPointCloud& cloud = clouds[k];
    cloud.link = link;
    // Both fingers share one shape in their own frames, so one cloud.
    const Link sampled = link == Link::kRightFinger ? Link::kLeftFinger : link;
    const LinkShape& shape = model.shape(sampled);
    const uint64_t link_seed = Rng::Mix(seed, static_cast<uint64_t>(sampled));
    if (!shape.has_primitives()) {
      cloud.points_L = SampleSurfacePoints(shape.mesh_L, points_per_link, link_seed);
    } else {
      // Rejection keeps only the outer surface of the overlapping shells.
      const double depth = TriangulationDepth(shape);
      cloud.points_L.resize(points_per_link, 3);
      int kept = 0;
      for (int round = 0; kept < points_per_link; ++round) {
        SCN_CHECK(round < 64);
        const PointCloud candidates =
            SampleSurfacePoints(shape.mesh_L, 4 * points_per_link, Rng::Mix(link_seed, round));
        for (int64_t i = 0; i < candidates.rows() && kept < points_per_link; ++i) {
          const Vec3 p = candidates.row(i).transpose().cast<double>();
          if (shape.PrimitiveSignedDistance(p) >= -depth)
            cloud.points_L.row(kept++) = candidates.row(i);
        }
      }
    }
    SCN_CHECK(cloud.points_L.rows() == points_per_link);
    cloud.centroid_L = cloud.points_L.cast<double>().colwise().mean().transpose();
  }
  return clouds;
}

void LinkQueryPoses(const Pose* X_BF, int64_t n, const LinkPointClouds& clouds, Pose* X_BQ) {
  int frame[kNumLearnedLinks];
  for (int k = 0; k < kNumLearnedLinks; ++k) frame[k] = LinkFrameIndex(clouds[k].link);
  for (int64_t i = 0; i < n; ++i) {
    for (int k = 0; k < kNumLearnedLinks; ++k) {
      SCN_CHECK(frame[k] >= 0);
      X_BQ[i * kNumLearnedLinks + k] =
          LinkQueryPose(X_BF[i * kNumFrames + frame[k]], clouds[k].centroid_L);
    }
  }
}

}  // namespace scn::panda
