// Mesh baselines scored with FCL mesh-mesh collision.
//
// "mc-fcl" (McFclChecker): the scene cloud (table points included; there is
// no true table) and the object cloud each become a scalar grid, then a
// mesh by marching cubes at iso 0, then an FCL BVH (OBBRSS). The grid is,
// by `reconstruction`:
//  - kPointField (default): the point field (point_field.h; fill below seen
//    surfaces on by default); surfaces are offset outwards by the ball
//    radius of each field.
//  - kOccupancy: the binary occupancy grid (BuildOccupancyGrid), the
//    published baseline's reconstruction: the surface lies half a pitch
//    around the nodes the points round to.
// A pose collides when the meshes touch (FCL) or, with `containment` on
// (default) and no triangles crossing, one solid contains the other: a
// vertex of each object shell is looked up in the scene grid (< 0: inside)
// and a vertex of each scene shell near the object in the object grid, like
// CollisionScene's containment rule. With containment off (the published
// protocol), an object wholly inside a reconstructed shell is free.
//
// "ground-truth" (GroundTruthChecker, exact): the true meshes. The scene is
// a scn::CollisionScene with the table box and the scene meshes, the object
// a scn::CollisionMesh, and a pose collides iff CollisionScene::Collides,
// the dataset labeller's rule (touching, penetration and containment), so it
// reproduces dataset labels. Datasets store the query mesh in the object's
// centroid frame Q and poses X_MQ: pass object_mesh_Q, centroid Zero and
// the poses as they are. It needs meshes: EncodeScene / EncodeObject
// (clouds) fail with FailedPrecondition; use EncodeSceneMeshes /
// EncodeObjectMesh.
//
// Both: probabilities are 0 or 1 (probabilistic = false, threshold 0.5);
// poses whose object centroid leaves `volume_M` are out of volume with
// probability 0 (common.h, the learned checker's rule). Poses are split over
// `threads` threads per call (core/common/parallel_for.h). Frames, layouts, validation and thread
// safety as CollisionChecker; FCL exceptions become InternalError.
#pragma once

#include <memory>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/baselines/common.h"
#include "core/baselines/point_field.h"
#include "core/engine/collision_checker.h"
#include "core/geometry/types.h"
#include "core/world/workcell_layout.h"

namespace scn::baselines {

// What the clouds are meshed from (see the top of this file).
enum class MeshReconstruction { kPointField, kOccupancy };

struct McFclOptions {
  // Used with MeshReconstruction::kPointField.
  PointFieldOptions scene_field = PointFieldOptions::SceneDefaults();
  PointFieldOptions object_field = PointFieldOptions::ObjectDefaults();
  Aabb volume_M = ModelVolume();  // scene points outside are dropped
  int threads = 0;                // per ScorePoses call; 0 = hardware threads
  MeshReconstruction reconstruction = MeshReconstruction::kPointField;
  // Used with MeshReconstruction::kOccupancy: 1 cm for both clouds, as
  // published.
  OccupancyGridOptions scene_occupancy;
  OccupancyGridOptions object_occupancy;
  // Also collide when, with no triangles crossing, one reconstructed solid
  // contains the other. Off in the published protocol.
  bool containment = true;
};

class McFclChecker final : public CollisionChecker {
 public:
  // InvalidArgument for bad options of the chosen reconstruction, a bad
  // volume or threads < 0.
  static absl::StatusOr<std::unique_ptr<McFclChecker>> Create(const McFclOptions& options = {});

  CheckerCapabilities capabilities() const override;  // "mc-fcl", exact = false
  const McFclOptions& options() const { return options_; }

  // The reconstructed meshes of encodings made by this class (scene in M,
  // object in O); nullptr for other encodings. For inspection and tests.
  static const TriangleMesh* SceneMesh(const SceneEncoding& scene);
  static const TriangleMesh* ObjectMesh(const ObjectEncoding& object);

 protected:
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud_M,
                                                                     int64_t n) const override;
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float* cloud_O,
                                                                       int64_t n) const override;
  absl::Status DoScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                            const float* poses, int64_t n, float* probabilities,
                            uint8_t* out_of_volume) const override;

 private:
  explicit McFclChecker(const McFclOptions& options) : options_(options) {}
  McFclOptions options_;
};

struct GroundTruthOptions {
  Aabb volume_M = ModelVolume();
  int threads = 0;  // per ScorePoses call; 0 = hardware threads
};

class GroundTruthChecker final : public CollisionChecker {
 public:
  // InvalidArgument for a bad volume or threads < 0.
  static absl::StatusOr<std::unique_ptr<GroundTruthChecker>> Create(
      const GroundTruthOptions& options = {});

  CheckerCapabilities capabilities() const override;  // "ground-truth", exact = true
  const GroundTruthOptions& options() const { return options_; }

  // Scene from true meshes in M (table excluded) plus the table box the
  // data generator labels with: top face at z = 0 centred at the origin,
  // table_size_x by table_size_y (datasets: the workcell layout's table),
  // `table_thickness` below z = 0 (the layout's, as CollisionScene's). Sizes of 0
  // mean no table. InvalidArgument for non-finite or out-of-range vertices,
  // bad face indices, or negative/non-finite table sizes.
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> EncodeSceneMeshes(
      const std::vector<TriangleMesh>& meshes_M, double table_size_x, double table_size_y,
      double table_thickness = TableLayout().thickness_m) const;
  // Object from its true mesh in O. `centroid_O` feeds the out-of-volume
  // rule (the cloud checkers use the object cloud's centroid); when absent
  // the mesh's centre of mass is used. For dataset meshes in Q pass
  // Vec3::Zero() (Q is centred on the object cloud's centroid).
  // InvalidArgument for an empty mesh, non-finite vertices or bad indices.
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> EncodeObjectMesh(
      const TriangleMesh& mesh_O, const std::optional<Vec3>& centroid_O = std::nullopt) const;

 protected:
  // FailedPrecondition: the ground truth needs meshes (see above).
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud_M,
                                                                     int64_t n) const override;
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float* cloud_O,
                                                                       int64_t n) const override;
  absl::Status DoScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                            const float* poses, int64_t n, float* probabilities,
                            uint8_t* out_of_volume) const override;

 private:
  explicit GroundTruthChecker(const GroundTruthOptions& options) : options_(options) {}
  GroundTruthOptions options_;
};

}  // namespace scn::baselines
