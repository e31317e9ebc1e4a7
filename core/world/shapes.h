// The procedural shape library: varied, watertight tabletop objects
// (2 cm to 30 cm), seeded and deterministic. Each shell of a generated mesh
// is closed and outward-facing; composite shapes (mug handles, unions) are
// several closed shells that may overlap.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/random.h"
#include "core/geometry/mesh_properties.h"
#include "core/geometry/types.h"

namespace scn {

enum class ShapeCategory : uint8_t {
  kBox = 0,
  kCylinder = 1,
  kBowl = 2,
  kMug = 3,
  kBottle = 4,
  kSuperquadric = 5,
  kUnion = 6,
  kConvexHull = 7,
  kUser = 8,   // loaded from a user mesh file
  kRobot = 9,  // a robot link or the gripper (query objects only)
};
constexpr int kNumProceduralCategories = 8;

const char* CategoryName(ShapeCategory category);
// Parses "box", "mug", ... ; InvalidArgument for unknown names.
absl::StatusOr<ShapeCategory> CategoryFromName(const std::string& name);

// An object ready for scenes: its mesh in the object frame O (origin at the
// centre of mass), its stable poses, and where it came from.
struct ObjectModel {
  std::string name;  // "mug-000123" or the user file's stem
  ShapeCategory category = ShapeCategory::kBox;
  uint64_t seed = 0;        // procedural seed (0 for user meshes)
  std::string source_path;  // user mesh file, empty for procedural
  TriangleMesh mesh_O;
  Aabb bounds_O;
  std::vector<StablePose> stable_poses;  // non-empty
};

// Generates the raw mesh of one category (frame: base centre at origin,
// z up). Sizes are drawn for tabletop objects; the longest side lies in
// [0.02, 0.30] m. Deterministic in the state of `rng`. Aborts for kUser and kRobot.
TriangleMesh GenerateShapeMesh(ShapeCategory category, Rng& rng);

// Building blocks of the library; each returns one closed, outward-facing
// shell in metres.
//
// Solid of revolution about the z axis. `profile_rz` is a polyline of
// (r, z) points that starts and ends on the axis (r = 0) with r > 0 in
// between, traced with the solid on its left (for a cylinder:
// (0,0) (R,0) (R,H) (0,H)). `segments` >= 3 points per ring, the first at
// angle 0 (on +x).
TriangleMesh RevolveProfile(const std::vector<Eigen::Vector2d>& profile_rz, int segments);
// Tube of `radius` along the polyline `centerline` (>= 2 points), `sides`
// >= 3 per ring, rings kept perpendicular by parallel transport. Open
// curves get flat end caps; closed loops (last point joined to the first,
// not repeated) get none and should be planar, or the seam twists.
TriangleMesh SweepTube(const std::vector<Vec3>& centerline, double radius, int sides,
                       bool closed_loop);
// Axis-aligned box of full side lengths `size`, centred at the origin.
TriangleMesh MakeBoxMesh(const Vec3& size);
// Concatenates the shells of `meshes` (no welding; they may overlap).
TriangleMesh MergeMeshes(const std::vector<TriangleMesh>& meshes);

// Full object: mesh re-centred on its centre of mass, stable poses computed.
absl::StatusOr<std::shared_ptr<const ObjectModel>> MakeProceduralObject(ShapeCategory category,
                                                                       uint64_t seed);
// Same from a user mesh; fails on meshes that are empty, degenerate, or
// outside the size range [0.005, 0.6] m (units must be metres).
absl::StatusOr<std::shared_ptr<const ObjectModel>> MakeObjectFromMesh(TriangleMesh mesh,
                                                                     const std::string& name,
                                                                     const std::string& path);

// Where scene and query objects come from: the procedural library, a
// directory of user meshes (OBJ, STL, PLY), or both mixed.
struct ObjectSourceOptions {
  std::string objects_dir;           // empty: procedural only
  double user_fraction = 1.0;        // with a dir: share of draws from user meshes
  std::vector<ShapeCategory> categories;  // procedural categories; empty: all
};

class ObjectSource {
 public:
  // Loads every mesh in objects_dir once (errors name the bad file).
  static absl::StatusOr<std::shared_ptr<ObjectSource>> Create(const ObjectSourceOptions& options);

  // Draws one object; deterministic in rng. Thread-safe (const, no shared
  // mutable state) for callers with their own Rng.
  absl::StatusOr<std::shared_ptr<const ObjectModel>> Sample(Rng& rng) const;
  size_t num_user_objects() const { return user_objects_.size(); }

 private:
  ObjectSourceOptions options_;
  std::vector<std::shared_ptr<const ObjectModel>> user_objects_;
};

}  // namespace scn
