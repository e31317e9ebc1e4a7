// The table-top scene generator of the method: a 1.0 x 1.6 m table and 10
// to 20 objects in stable poses with random yaw, none touching another,
// all inside the scene volume.
#pragma once

#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/random.h"
#include "core/world/collision.h"
#include "core/world/shapes.h"

namespace scn {

// The scene volume in the model frame M (table top at z = 0, centred).
struct SceneVolume {
  Vec3 lower{-0.5, -0.8, -0.06};
  Vec3 upper{0.5, 0.8, 0.30};
  bool Contains(const Vec3& p) const {
    return (p.array() >= lower.array()).all() && (p.array() < upper.array()).all();
  }
};

struct SceneOptions {
  // The workcell layout's table (core/world/workcell_layout.h).
  double table_size_x = TableLayout().size_x_m;
  double table_size_y = TableLayout().size_y_m;
  int min_objects = 10;
  int max_objects = 20;
  int placement_attempts = 30;  // per object before giving up on it
  // When > 0, a resting pose whose footprint is wider than this in every
  // horizontal direction is not used (a parallel gripper of this opening
  // cannot close on it): scenes of graspable objects, as a rearrangement
  // benchmark wants. 0 keeps every object (and the random stream of
  // scenes generated before this option).
  double max_footprint_width = 0;  // m
  SceneVolume volume;
};

struct SceneObject {
  std::shared_ptr<const ObjectModel> model;
  std::shared_ptr<const CollisionMesh> collision;
  Pose X_WO;  // object frame O (centre of mass) in the world / model frame
};

struct Scene {
  std::vector<SceneObject> objects;
  CollisionScene collision;  // table + objects
  SceneOptions options;
};

// Generates a scene; objects that cannot be placed after the attempts are
// skipped, so a scene may hold fewer than drawn (never fewer than 1).
absl::StatusOr<Scene> GenerateScene(const ObjectSource& source, Rng& rng,
                                    const SceneOptions& options = SceneOptions());

// Draws a stable pose (by probability) with yaw, its resting face on z = 0,
// centre of mass over (x, y).
Pose SampleRestingPose(const ObjectModel& model, double x, double y, Rng& rng);

// The table top as a mesh (a thin box, top at z = 0) for rendering.
TriangleMesh MakeTableMesh(double size_x, double size_y,
                           double thickness = TableLayout().thickness_m);

}  // namespace scn
