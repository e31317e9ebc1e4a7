#include "core/baselines/mesh_checker.h"

#include <fcl/geometry/bvh/BVH_model.h>
#include <fcl/math/bv/OBBRSS.h>
#include <fcl/narrowphase/collision.h>

#include <cmath>
#include <exception>
#include <limits>
#include <numeric>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/baselines/marching_cubes.h"
#include "core/common/stopwatch.h"
#include "core/geometry/mesh_properties.h"
#include "core/world/collision.h"
#include "core/world/internal/fcl_bvh.h"

namespace scn::baselines {
namespace {

using Bvh = internal::ObbrssBvh;

// Poses per thread below which splitting does not pay for a thread start.
constexpr int64_t kMinPosesPerThread = 16;

std::shared_ptr<const Bvh> BuildBvh(const TriangleMesh& mesh) {
  if (mesh.empty()) return nullptr;
  return internal::BuildObbrssBvh(mesh);
}

size_t BvhBytes(const Bvh* bvh) {
  if (bvh == nullptr) return 0;
  return sizeof(Bvh) + static_cast<size_t>(bvh->getNumBVs()) * sizeof(fcl::BVNode<fcl::OBBRSSd>) +
         static_cast<size_t>(bvh->num_vertices) * sizeof(fcl::Vector3d) +
         static_cast<size_t>(bvh->num_tris) * sizeof(fcl::Triangle);
}

size_t MeshBytes(const TriangleMesh& m) {
  return static_cast<size_t>(m.num_vertices()) * 3 * sizeof(double) +
         static_cast<size_t>(m.num_faces()) * 3 * sizeof(int32_t);
}

// One vertex of each connected shell (faces joined through shared vertices).
std::vector<Vec3> ShellPoints(const TriangleMesh& mesh) {
  std::vector<int32_t> parent(mesh.num_vertices());
  std::iota(parent.begin(), parent.end(), 0);
  auto find = [&](int32_t x) {
    while (parent[x] != x) x = parent[x] = parent[parent[x]];
    return x;
  };
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const int32_t a = find(mesh.faces(f, 0));
    parent[find(mesh.faces(f, 1))] = a;
    parent[find(mesh.faces(f, 2))] = a;
  }
  std::vector<char> seen(mesh.num_vertices(), 0);
  std::vector<Vec3> out;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const int32_t v = mesh.faces(f, 0), r = find(v);
    if (seen[r]) continue;
    seen[r] = 1;
    out.push_back(mesh.vertices.row(v).transpose());
  }
  return out;
}

fcl::Transform3d ToFcl(const Pose& X) {
  fcl::Transform3d T = fcl::Transform3d::Identity();
  T.linear() = X.linear();
  T.translation() = X.translation();
  return T;
}

double DistanceToBox(const Vec3& p, const Aabb& b) {
  return (b.min - p).cwiseMax(p - b.max).cwiseMax(0.0).norm();
}

// Half-open, as the learned checker crops scene clouds.
bool InVolume(const float* p, const Aabb& v) {
  for (int a = 0; a < 3; ++a)
    if (!(p[a] >= v.min[a] && p[a] < v.max[a])) return false;
  return true;
}

// Scene points inside the volume, n x 3.
std::vector<float> CropToVolume(const float* cloud, int64_t n, const Aabb& volume) {
  std::vector<float> kept;
  kept.reserve(3 * n);
  for (int64_t i = 0; i < n; ++i)
    if (InVolume(cloud + 3 * i, volume)) kept.insert(kept.end(), cloud + 3 * i, cloud + 3 * i + 3);
  return kept;
}

Aabb PointBounds(const float* p, int64_t n) {
  Aabb b;
  b.min = Vec3::Constant(std::numeric_limits<double>::infinity());
  b.max = -b.min;
  for (int64_t i = 0; i < n; ++i) {
    const Vec3 q(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
    b.min = b.min.cwiseMin(q);
    b.max = b.max.cwiseMax(q);
  }
  return b;
}

Vec3 Centroid(const float* p, int64_t n) {
  Vec3 c = Vec3::Zero();
  for (int64_t i = 0; i < n; ++i) c += Vec3(p[3 * i], p[3 * i + 1], p[3 * i + 2]);
  return c / static_cast<double>(n);
}

class McFclScene final : public SceneEncoding {
 public:
  size_t bytes() const override {
    return sizeof(*this) + field.bytes() + MeshBytes(mesh) + BvhBytes(bvh.get()) +
           shell_points_M.size() * sizeof(Vec3);
  }
  ScalarGrid field;  // in M
  TriangleMesh mesh;
  std::shared_ptr<const Bvh> bvh;  // null: nothing reconstructed
  Aabb mesh_bounds;
  std::vector<Vec3> shell_points_M;
};

class McFclObject final : public ObjectEncoding {
 public:
  size_t bytes() const override {
    return sizeof(*this) + field.bytes() + MeshBytes(mesh) + BvhBytes(bvh.get()) +
           shell_points_O.size() * sizeof(Vec3);
  }
  ScalarGrid field;  // in O
  TriangleMesh mesh;
  std::shared_ptr<const Bvh> bvh;
  Vec3 sphere_center_O = Vec3::Zero();  // bounds the mesh
  double sphere_radius = 0;
  std::vector<Vec3> shell_points_O;
};

// The grid whose iso-0 surface is the reconstruction of n points (n x 3):
// a point field over `bounds`, or the occupancy grid over the points' box.
absl::StatusOr<ScalarGrid> BuildReconstructionGrid(const float* points, int64_t n,
                                                   const Aabb& bounds,
                                                   MeshReconstruction reconstruction,
                                                   const PointFieldOptions& field,
                                                   const OccupancyGridOptions& occupancy) {
  if (reconstruction == MeshReconstruction::kOccupancy)
    return BuildOccupancyGrid(points, n, occupancy);
  return BuildPointField(points, n, bounds, field);
}

absl::Status ValidateThreads(int threads) {
  if (threads < 0) return absl::InvalidArgumentError("threads must be >= 0 (0: hardware threads)");
  return absl::OkStatus();
}

absl::Status ValidateMesh(const TriangleMesh& mesh, const std::string& what) {
  if (mesh.num_faces() == 0) return absl::InvalidArgumentError(what + " has no faces");
  constexpr double kMaxCoordinate = 1e3;  // metres
  for (int64_t i = 0; i < mesh.num_vertices(); ++i)
    for (int a = 0; a < 3; ++a)
      if (!(std::abs(mesh.vertices(i, a)) <= kMaxCoordinate))
        return absl::InvalidArgumentError(absl::StrFormat(
            "%s: vertex %d is NaN, infinite or beyond %g m", what, i, kMaxCoordinate));
  for (int64_t f = 0; f < mesh.num_faces(); ++f)
    for (int a = 0; a < 3; ++a)
      if (mesh.faces(f, a) < 0 || mesh.faces(f, a) >= mesh.num_vertices())
        return absl::InvalidArgumentError(absl::StrFormat("%s: face %d refers to vertex %d of %d",
                                                          what, f, mesh.faces(f, a),
                                                          mesh.num_vertices()));
  return absl::OkStatus();
}

}  // namespace

// ---------------------------------------------------------------- mc-fcl

absl::StatusOr<std::unique_ptr<McFclChecker>> McFclChecker::Create(const McFclOptions& options) {
  absl::Status st;
  if (options.reconstruction == MeshReconstruction::kOccupancy) {
    st = ValidateOccupancyGridOptions(options.scene_occupancy);
    if (!st.ok())
      return absl::InvalidArgumentError(absl::StrCat("scene_occupancy: ", st.message()));
    st = ValidateOccupancyGridOptions(options.object_occupancy);
    if (!st.ok())
      return absl::InvalidArgumentError(absl::StrCat("object_occupancy: ", st.message()));
  } else if (options.reconstruction == MeshReconstruction::kPointField) {
    st = ValidatePointFieldOptions(options.scene_field);
    if (!st.ok()) return absl::InvalidArgumentError(absl::StrCat("scene_field: ", st.message()));
    st = ValidatePointFieldOptions(options.object_field);
    if (!st.ok()) return absl::InvalidArgumentError(absl::StrCat("object_field: ", st.message()));
  } else {
    return absl::InvalidArgumentError("mc-fcl: unknown reconstruction");
  }
  if (st = ValidateVolume(options.volume_M); !st.ok()) return st;
  if (st = ValidateThreads(options.threads); !st.ok()) return st;
  return std::unique_ptr<McFclChecker>(new McFclChecker(options));
}

CheckerCapabilities McFclChecker::capabilities() const {
  CheckerCapabilities c;
  c.name = "mc-fcl";
  c.exact = false;
  c.probabilistic = false;
  c.default_threshold = 0.5;
  c.volume_M = options_.volume_M;
  return c;
}

const TriangleMesh* McFclChecker::SceneMesh(const SceneEncoding& scene) {
  const auto* s = dynamic_cast<const McFclScene*>(&scene);
  return s ? &s->mesh : nullptr;
}

const TriangleMesh* McFclChecker::ObjectMesh(const ObjectEncoding& object) {
  const auto* o = dynamic_cast<const McFclObject*>(&object);
  return o ? &o->mesh : nullptr;
}

absl::StatusOr<std::shared_ptr<const SceneEncoding>> McFclChecker::DoEncodeScene(
    const float* cloud_M, int64_t n) const {
  const auto t0 = SteadyClock::now();
  const std::vector<float> kept = CropToVolume(cloud_M, n, options_.volume_M);
  const int64_t m = static_cast<int64_t>(kept.size() / 3);
  if (m == 0) return absl::InvalidArgumentError("mc-fcl: no scene point lies inside the volume");
  const bool point_field = options_.reconstruction == MeshReconstruction::kPointField;
  Aabb bounds = PointBounds(kept.data(), m);
  // Filled columns reach the bottom of the volume, as a table would.
  if (point_field && options_.scene_field.fill_below)
    bounds.min.z() = std::min(bounds.min.z(), options_.volume_M.min.z());
  auto enc = std::make_shared<McFclScene>();
  auto field = BuildReconstructionGrid(kept.data(), m, bounds, options_.reconstruction,
                                       options_.scene_field, options_.scene_occupancy);
  if (!field.ok()) return field.status();
  enc->field = *std::move(field);
  enc->mesh = MarchingCubes(enc->field, 0.0f);
  try {
    enc->bvh = BuildBvh(enc->mesh);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("mc-fcl: FCL failed on the scene mesh: ", e.what()));
  }
  if (!enc->mesh.empty()) enc->mesh_bounds = ComputeBounds(enc->mesh);
  if (options_.containment) enc->shell_points_M = ShellPoints(enc->mesh);
  enc->points_in = n;
  enc->points_kept = m;
  enc->points_outside = n - m;
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const SceneEncoding>(std::move(enc));
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> McFclChecker::DoEncodeObject(
    const float* cloud_O, int64_t n) const {
  const auto t0 = SteadyClock::now();
  auto enc = std::make_shared<McFclObject>();
  enc->centroid_O = Centroid(cloud_O, n);
  auto field = BuildReconstructionGrid(cloud_O, n, PointBounds(cloud_O, n), options_.reconstruction,
                                       options_.object_field, options_.object_occupancy);
  if (!field.ok()) return field.status();
  enc->field = *std::move(field);
  enc->mesh = MarchingCubes(enc->field, 0.0f);
  try {
    enc->bvh = BuildBvh(enc->mesh);
  } catch (const std::exception& e) {
    return absl::InternalError(absl::StrCat("mc-fcl: FCL failed on the object mesh: ", e.what()));
  }
  if (!enc->mesh.empty()) {
    const Aabb b = ComputeBounds(enc->mesh);
    enc->sphere_center_O = b.center();
    enc->sphere_radius = 0.5 * b.extent().norm();
  }
  if (options_.containment) enc->shell_points_O = ShellPoints(enc->mesh);
  enc->points_in = n;
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const ObjectEncoding>(std::move(enc));
}

absl::Status McFclChecker::DoScorePoses(const SceneEncoding& scene_in,
                                        const ObjectEncoding& object_in, const float* poses,
                                        int64_t n, float* probabilities,
                                        uint8_t* out_of_volume) const {
  const auto* scene = dynamic_cast<const McFclScene*>(&scene_in);
  const auto* object = dynamic_cast<const McFclObject*>(&object_in);
  if (scene == nullptr || object == nullptr)
    return absl::InvalidArgumentError("mc-fcl: the encodings were not made by an mc-fcl checker");
  const Aabb& volume = options_.volume_M;
  auto collides = [&](const Pose& X_MO) {
    const Vec3 c_M = X_MO * object->sphere_center_O;
    if (DistanceToBox(c_M, scene->mesh_bounds) > object->sphere_radius) return false;
    fcl::CollisionRequestd request;  // one contact, no details
    fcl::CollisionResultd result;
    fcl::collide(scene->bvh.get(), fcl::Transform3d::Identity(), object->bvh.get(), ToFcl(X_MO),
                 request, result);
    if (result.isCollision()) return true;
    if (!options_.containment) return false;
    // No crossing triangles: one solid may still contain the other.
    for (const Vec3& p_O : object->shell_points_O)
      if (scene->field.Sample(X_MO * p_O) < 0) return true;
    const Pose X_OM = X_MO.inverse();
    const double r2 = object->sphere_radius * object->sphere_radius;
    for (const Vec3& p_M : scene->shell_points_M)
      if ((p_M - c_M).squaredNorm() <= r2 && object->field.Sample(X_OM * p_M) < 0) return true;
    return false;
  };
  return ScorePosesInVolume(poses, n, object->centroid_O, volume, options_.threads,
                            kMinPosesPerThread, "mc-fcl: FCL failed", probabilities,
                            out_of_volume, [&](const float* row) {
                              const bool hit =
                                  scene->bvh && object->bvh && collides(PoseFromRow12(row));
                              return hit ? 1.f : 0.f;
                            });
}

// ---------------------------------------------------------------- ground truth

namespace {

class GtScene final : public SceneEncoding {
 public:
  size_t bytes() const override { return bytes_; }
  CollisionScene scene;
  size_t bytes_ = 0;
};

class GtObject final : public ObjectEncoding {
 public:
  size_t bytes() const override { return sizeof(*this) + 2 * MeshBytes(mesh->mesh()); }
  std::shared_ptr<const CollisionMesh> mesh;
};

}  // namespace

absl::StatusOr<std::unique_ptr<GroundTruthChecker>> GroundTruthChecker::Create(
    const GroundTruthOptions& options) {
  absl::Status st = ValidateVolume(options.volume_M);
  if (!st.ok()) return st;
  if (st = ValidateThreads(options.threads); !st.ok()) return st;
  return std::unique_ptr<GroundTruthChecker>(new GroundTruthChecker(options));
}

CheckerCapabilities GroundTruthChecker::capabilities() const {
  CheckerCapabilities c;
  c.name = "ground-truth";
  c.exact = true;
  c.probabilistic = false;
  c.default_threshold = 0.5;
  c.volume_M = options_.volume_M;
  return c;
}

absl::StatusOr<std::shared_ptr<const SceneEncoding>> GroundTruthChecker::EncodeSceneMeshes(
    const std::vector<TriangleMesh>& meshes_M, double table_size_x, double table_size_y,
    double table_thickness) const {
  const auto t0 = SteadyClock::now();
  const bool no_table = table_size_x == 0 && table_size_y == 0;
  if (!no_table && !(std::isfinite(table_size_x) && std::isfinite(table_size_y) &&
                     table_size_x > 0 && table_size_y > 0))
    return absl::InvalidArgumentError(absl::StrFormat(
        "ground-truth: table size %g x %g m must be positive (or 0 x 0 for no table)", table_size_x,
        table_size_y));
  if (!no_table && !(std::isfinite(table_thickness) && table_thickness > 0))
    return absl::InvalidArgumentError(
        absl::StrFormat("ground-truth: table thickness %g m must be positive", table_thickness));
  auto enc = std::make_shared<GtScene>();
  size_t bytes = sizeof(GtScene);
  try {
    for (size_t i = 0; i < meshes_M.size(); ++i) {
      absl::Status st = ValidateMesh(meshes_M[i], absl::StrFormat("scene mesh %d", i));
      if (!st.ok()) return st;
      enc->scene.AddObject(CollisionMesh::Create(meshes_M[i]), Pose::Identity());
      bytes += 2 * MeshBytes(meshes_M[i]);
    }
  } catch (const std::exception& e) {
    return absl::InternalError(
        absl::StrCat("ground-truth: FCL failed on a scene mesh: ", e.what()));
  }
  if (!no_table) enc->scene.SetTable(table_size_x, table_size_y, table_thickness);
  enc->bytes_ = bytes;
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const SceneEncoding>(std::move(enc));
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> GroundTruthChecker::EncodeObjectMesh(
    const TriangleMesh& mesh_O, const std::optional<Vec3>& centroid_O) const {
  const auto t0 = SteadyClock::now();
  absl::Status st = ValidateMesh(mesh_O, "object mesh");
  if (!st.ok()) return st;
  if (centroid_O && !centroid_O->allFinite())
    return absl::InvalidArgumentError("ground-truth: object centroid is not finite");
  auto enc = std::make_shared<GtObject>();
  try {
    enc->mesh = CollisionMesh::Create(mesh_O);
  } catch (const std::exception& e) {
    return absl::InternalError(
        absl::StrCat("ground-truth: FCL failed on the object mesh: ", e.what()));
  }
  enc->centroid_O = centroid_O ? *centroid_O : ComputeCenterOfMass(mesh_O);
  enc->points_in = mesh_O.num_vertices();
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const ObjectEncoding>(std::move(enc));
}

absl::StatusOr<std::shared_ptr<const SceneEncoding>> GroundTruthChecker::DoEncodeScene(
    const float*, int64_t) const {
  return absl::FailedPreconditionError(
      "ground-truth needs the true scene meshes: use EncodeSceneMeshes, not a cloud");
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> GroundTruthChecker::DoEncodeObject(
    const float*, int64_t) const {
  return absl::FailedPreconditionError(
      "ground-truth needs the true object mesh: use EncodeObjectMesh, not a cloud");
}

absl::Status GroundTruthChecker::DoScorePoses(const SceneEncoding& scene_in,
                                              const ObjectEncoding& object_in, const float* poses,
                                              int64_t n, float* probabilities,
                                              uint8_t* out_of_volume) const {
  const auto* scene = dynamic_cast<const GtScene*>(&scene_in);
  const auto* object = dynamic_cast<const GtObject*>(&object_in);
  if (scene == nullptr || object == nullptr)
    return absl::InvalidArgumentError(
        "ground-truth: the encodings were not made by EncodeSceneMeshes / EncodeObjectMesh");
  const Aabb& volume = options_.volume_M;
  return ScorePosesInVolume(poses, n, object->centroid_O, volume, options_.threads,
                            kMinPosesPerThread, "ground-truth: FCL failed", probabilities,
                            out_of_volume, [&](const float* row) {
                              return scene->scene.Collides(*object->mesh, PoseFromRow12(row))
                                         ? 1.f
                                         : 0.f;
                            });
}

}  // namespace scn::baselines
