#include "core/world/scene.h"

#include <cmath>

#include "core/geometry/polygon2d.h"
#include "core/geometry/pose.h"

namespace scn {
namespace {

// The posed mesh's narrowest horizontal width (its vertices' footprint).
double FootprintWidth(const TriangleMesh& mesh_O, const Pose& X_WO) {
  std::vector<Eigen::Vector2d> flat;
  flat.reserve(mesh_O.vertices.rows());
  for (Eigen::Index i = 0; i < mesh_O.vertices.rows(); ++i) {
    const Vec3 p = X_WO * mesh_O.vertices.row(i).cast<double>().transpose();
    flat.emplace_back(p.x(), p.y());
  }
  return MinWidth(ConvexHull2d(std::move(flat)));
}

}  // namespace

TriangleMesh MakeTableMesh(double size_x, double size_y, double thickness) {
  TriangleMesh m = MakeBoxMesh(Vec3(size_x, size_y, thickness));
  m.vertices.col(2).array() -= 0.5 * thickness;
  return m;
}

Pose SampleRestingPose(const ObjectModel& model, double x, double y, Rng& rng) {
  // Pick a stable pose by its probability.
  double u = rng.Uniform();
  size_t k = 0;
  for (; k + 1 < model.stable_poses.size(); ++k) {
    u -= model.stable_poses[k].probability;
    if (u < 0) break;
  }
  const Pose& X_TO = model.stable_poses[k].X_TO;
  const double yaw = rng.Uniform(-M_PI, M_PI);
  Pose X_WT = Pose::Identity();
  X_WT.linear() = AxisAngle(Vec3::UnitZ(), yaw);
  X_WT.translation() = Vec3(x, y, 0);
  return X_WT * X_TO;
}

absl::StatusOr<Scene> GenerateScene(const ObjectSource& source, Rng& rng,
                                    const SceneOptions& options) {
  if (options.min_objects < 1 || options.max_objects < options.min_objects) {
    return absl::InvalidArgumentError("GenerateScene: need 1 <= min_objects <= max_objects");
  }
  Scene scene;
  scene.options = options;
  scene.collision.SetTable(options.table_size_x, options.table_size_y);
  const int target = static_cast<int>(rng.UniformInt(options.min_objects, options.max_objects));
  const SceneVolume& vol = options.volume;
  // Objects that fail to fit are replaced by new draws, up to a budget, so
  // scenes reach their drawn count whenever the table has room.
  int draws_left = target * (options.max_footprint_width > 0 ? 10 : 3);
  while (static_cast<int>(scene.objects.size()) < target && draws_left-- > 0) {
    auto model_or = source.Sample(rng);
    if (!model_or.ok()) return model_or.status();
    std::shared_ptr<const ObjectModel> model = *model_or;
    auto collision = CollisionMesh::Create(model->mesh_O);
    for (int attempt = 0; attempt < options.placement_attempts; ++attempt) {
      const double x = rng.Uniform(vol.lower.x(), vol.upper.x());
      const double y = rng.Uniform(vol.lower.y(), vol.upper.y());
      const Pose X_WO = SampleRestingPose(*model, x, y, rng);
      const Aabb b = TransformBounds(X_WO, model->bounds_O);
      if (b.min.x() < vol.lower.x() || b.min.y() < vol.lower.y() || b.max.x() > vol.upper.x() ||
          b.max.y() > vol.upper.y() || b.max.z() > vol.upper.z()) {
        continue;
      }
      if (options.max_footprint_width > 0 &&
          FootprintWidth(model->mesh_O, X_WO) > options.max_footprint_width) {
        continue;
      }
      if (scene.collision.CollidesWithObjects(*collision, X_WO)) continue;
      scene.collision.AddObject(collision, X_WO);
      scene.objects.push_back({model, collision, X_WO});
      break;
    }
  }
  if (scene.objects.empty()) {
    return absl::InternalError("GenerateScene: could not place any object on the table");
  }
  return scene;
}

}  // namespace scn
