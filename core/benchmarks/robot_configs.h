// Panda configurations for the robot benchmark and their ground truth.
//
// Configurations come in two kinds, both kept only when at least one learned
// link (panda::kLearnedLinks) has its cloud centroid, the point every checker
// places, inside `reach_volume_M`, and redrawn when the published
// self-collision capsules collide (a planner never asks those):
//  - kIk: the TCP sent by inverse kinematics to a random pose in the scene:
//    position uniform in `target_volume_M`, approach axis (TCP z) within
//    `max_tilt_deg` of straight down, random yaw about it; then Gaussian
//    joint noise (`joint_noise` rad per joint), clamped to the limits. Many
//    land in or near objects and the table: the hard cases.
//  - kRandom: joints uniform within the limits.
// The finger opening is uniform in [0, panda::kMaxOpening].
//
// Frames: M the model frame (table top at z = 0, table x in [-0.5, 0.5],
// y in [-0.8, 0.8]), B the robot base, L a link frame, H the hand, O a held
// object's frame. X_MB places the base. Units: metres and radians.
#pragma once

#include <cstdint>
#include <memory>
#include <vector>

#include "absl/status/statusor.h"
#include "core/common/random.h"
#include "core/geometry/types.h"
#include "core/robot/link_geometry.h"
#include "core/robot/panda_model.h"
#include "core/robot/self_collision.h"
#include "core/world/collision.h"
#include "core/world/workcell_layout.h"

namespace scn::benchmarks {

// The default base pose X_MB, RobotBenchmarkLayout's
// (core/world/workcell_layout.h): beside the table's -x edge (the camera's
// side, so the camera looks over the robot's shoulder as a head camera
// would), 0.1 m clear of it (link0's collision shape stays off the table),
// at the table-top height, base x axis facing +x (the table centre). From
// there the arm reaches the near 0.8 m of the table.
Pose DefaultRobotBasePose();

enum class ConfigKind : uint8_t { kIk = 0, kRandom = 1 };
const char* ConfigKindName(ConfigKind kind);  // "ik", "random"

struct RobotConfig {
  panda::JointVector q = panda::JointVector::Zero();
  double opening = panda::kMaxOpening;  // m, total between the fingers
  ConfigKind kind = ConfigKind::kRandom;
  bool held = false;  // holds the scene's object in the hand
};

struct ConfigSamplerOptions {
  Pose X_MB = DefaultRobotBasePose();
  // The checkers' volume (baselines::ModelVolume()).
  Aabb reach_volume_M{Vec3(-0.5, -0.8, -0.06), Vec3(0.5, 0.8, 0.30)};
  // IK target positions (TCP) are drawn uniformly here.
  Aabb target_volume_M{Vec3(-0.5, -0.8, 0.0), Vec3(0.5, 0.8, 0.25)};
  double max_tilt_deg = 60;  // approach axis from straight down, degrees
  double joint_noise = 0.1;  // rad, std of the noise added to IK solutions
  int ik_restarts = 20;      // random restarts per IK target
  int max_draws = 1000;      // draws per kept configuration before giving up
  // The link clouds whose centroids the reach test uses; give the same
  // count and seed as RobotCollisionChecker::Create.
  int points_per_link = 1024;
  uint64_t link_cloud_seed = 0;
};

class RobotConfigSampler {
 public:
  // InvalidArgument for a bad volume, negative noise or tilt outside
  // [0, 180], ik_restarts < 0, max_draws < 1 or points_per_link < 1.
  static absl::StatusOr<std::unique_ptr<RobotConfigSampler>> Create(
      const panda::LinkCollisionModel& links, const ConfigSamplerOptions& options);

  // n configurations of `kind` (held = false), deterministic in the state of
  // `rng`. ResourceExhausted when max_draws draws give no configuration
  // (a base pose from which the arm cannot reach the volume).
  absl::StatusOr<std::vector<RobotConfig>> Sample(ConfigKind kind, int n, Rng& rng) const;

  // True when some learned link's cloud centroid lies in reach_volume_M.
  bool Reaches(const panda::JointVector& q, double opening) const;
  const ConfigSamplerOptions& options() const { return options_; }
  // The learned links' cloud centroids in their link frames (kLearnedLinks
  // order).
  const std::vector<Vec3>& link_centroids_L() const { return centroids_L_; }

 private:
  RobotConfigSampler() = default;
  ConfigSamplerOptions options_;
  std::vector<Vec3> centroids_L_;  // kLearnedLinks order
  panda::SelfCollisionChecker self_;
};

// FCL ground truth of the learned links (kLearnedLinks order) and a held
// object against a scene (its table and objects): contact, penetration and
// containment collide (CollisionScene::Collides, the dataset labeller's
// rule). The base (link0) never moves and is not labelled.
class RobotGroundTruth {
 public:
  explicit RobotGroundTruth(const panda::LinkCollisionModel& links);

  // Writes kNumLearnedLinks labels (1 = collision), plus one for the held
  // object when `held` is not null (its mesh in O, held at X_HO), into
  // caller-owned `labels`. Thread-safe.
  void Label(const CollisionScene& scene, const Pose& X_MB, const RobotConfig& config,
             const CollisionMesh* held, const Pose& X_HO, uint8_t* labels) const;

 private:
  std::vector<std::shared_ptr<const CollisionMesh>> meshes_L_;  // kLearnedLinks order
};

}  // namespace scn::benchmarks
