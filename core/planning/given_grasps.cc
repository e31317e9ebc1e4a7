#include "core/planning/given_grasps.h"

#include <cmath>

#include "core/common/status.h"
#include "core/planning/grasp_sampler.h"
#include "core/planning/gripper.h"
#include "core/world/collision.h"

namespace scn::planning {

absl::StatusOr<std::vector<GivenGrasp>> SampleTrueMeshGrasps(const TriangleMesh& mesh_O,
                                                             const Pose& X_WO,
                                                             const TrueMeshGraspOptions& options,
                                                             uint64_t seed) {
  if (mesh_O.num_faces() == 0)
    return absl::InvalidArgumentError("SampleTrueMeshGrasps: empty mesh");
  if (options.num_grasps < 0 || options.num_grasps > 1000 ||
      !(options.opening > 0 && options.opening <= panda::kMaxOpening) ||
      !(options.pregrasp_offset >= 0 && options.pregrasp_offset <= 0.3) ||
      options.approach_checks < 0 || options.approach_checks > 100 || options.oversample < 1 ||
      options.oversample > 20 || !std::isfinite(options.table_z_W) ||
      !(options.table_clearance >= 0) || !(std::abs(options.max_approach_elevation_deg) <= 90)) {
    return absl::InvalidArgumentError(
        "SampleTrueMeshGrasps: num_grasps in [0, 1000], opening in (0, 0.08] m, "
        "pregrasp_offset in [0, 0.3] m, approach_checks in [0, 100], oversample in [1, 20], "
        "a finite table height, clearance >= 0, elevation in [-90, 90] degrees");
  }
  SCN_ASSIGN_OR_RETURN(Gripper gripper,
                       Gripper::Create(panda::LinkCollisionModel::BuiltIn(), options.opening));
  AntipodalSamplerOptions sampler;
  sampler.num_grasps =
      options.usable_on_table ? options.oversample * options.num_grasps : options.num_grasps;
  if (options.usable_on_table) sampler.approaches_per_contact = 4;
  SCN_ASSIGN_OR_RETURN(std::vector<Grasp> grasps,
                       SampleAntipodalGrasps(mesh_O, gripper, sampler, seed));
  // The table test's cloud: the gripper mesh's vertices, whose lowest is
  // the gripper's lowest point.
  const PointCloud vertices_H = gripper.mesh_H().vertices.cast<float>();
  const double max_up = std::sin(options.max_approach_elevation_deg * M_PI / 180);
  const double z_min = options.table_z_W + options.table_clearance;
  auto usable = [&](const Pose& X_WH) {
    if (!options.usable_on_table) return true;
    return X_WH.linear()(2, 2) <= max_up && AboveTable(vertices_H, X_WH, z_min) &&
           AboveTable(vertices_H, PreGraspPose(X_WH, options.pregrasp_offset), z_min);
  };
  // The sampler tests the grasp itself; the hand comes in from the
  // pre-grasp, and the target is left out of the checker's scene (it would
  // collide with every grasp), so the true mesh must clear the approach.
  CollisionScene object_O;
  object_O.AddObject(CollisionMesh::Create(mesh_O), Pose::Identity());
  std::vector<GivenGrasp> out;
  for (const Grasp& g : grasps) {
    if (static_cast<int>(out.size()) >= options.num_grasps) break;
    if (!usable(X_WO * g.X_OH)) continue;
    bool free = true;
    const int steps = options.approach_checks + 1;
    for (int k = 1; k <= steps && free && options.pregrasp_offset > 0; ++k) {
      const double back = options.pregrasp_offset * k / steps;
      free = !object_O.Collides(*gripper.collision(), PreGraspPose(g.X_OH, back));
    }
    if (!free) continue;
    GivenGrasp given;
    given.X_WH = X_WO * g.X_OH;
    given.width = g.width;
    given.standoff = g.standoff;
    given.contact1_W = X_WO * g.contact1_O;
    given.contact2_W = X_WO * g.contact2_O;
    out.push_back(given);
  }
  return out;
}

std::vector<CloudGrasp> GivenGraspsInBase(const std::vector<GivenGrasp>& grasps_W, const Pose& X_BW,
                                          double pregrasp_offset) {
  std::vector<CloudGrasp> out;
  out.reserve(grasps_W.size());
  for (const GivenGrasp& g : grasps_W) {
    CloudGrasp c;
    c.X_BH = X_BW * g.X_WH;
    c.X_BH_pregrasp = PreGraspPose(c.X_BH, pregrasp_offset);
    c.width = g.width;
    c.standoff = g.standoff;
    c.antipodal_angle = 0;
    c.contact1_B = c.touch1_B = X_BW * g.contact1_W;
    c.contact2_B = c.touch2_B = X_BW * g.contact2_W;
    out.push_back(c);
  }
  return out;
}

std::vector<CloudGrasp> KeepReachableFromAbove(const std::vector<CloudGrasp>& candidates_B,
                                               const PointCloud& gripper_cloud_H,
                                               const CloudGraspOptions& sampler) {
  const double max_up = std::sin(sampler.max_approach_elevation_deg * M_PI / 180);
  const double z_min = sampler.table_z + sampler.table_clearance;
  std::vector<CloudGrasp> out;
  for (const CloudGrasp& c : candidates_B) {
    if (c.X_BH.linear()(2, 2) > max_up) continue;  // the approach (hand z) from below
    if (!AboveTable(gripper_cloud_H, c.X_BH, z_min) ||
        !AboveTable(gripper_cloud_H, c.X_BH_pregrasp, z_min))
      continue;
    out.push_back(c);
  }
  return out;
}

}  // namespace scn::planning
