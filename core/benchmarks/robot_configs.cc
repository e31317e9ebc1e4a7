#include "core/benchmarks/robot_configs.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "core/geometry/pose.h"
#include "core/robot/ik.h"
#include "core/robot/kinematics.h"

namespace scn::benchmarks {
namespace {

using panda::kNumJoints;
using panda::kNumLearnedLinks;

// The usual Panda "ready" pose: the IK seed, so solutions stay on the
// elbow-up branch a planner starts from.
constexpr double kReadyPose[kNumJoints] = {0, -0.785, 0, -2.356, 0, 1.571, 0.785};

bool ValidAabb(const Aabb& b) {
  return b.min.allFinite() && b.max.allFinite() && (b.min.array() < b.max.array()).all();
}

Vec3 UniformIn(const Aabb& b, Rng& rng) {
  return Vec3(rng.Uniform(b.min.x(), b.max.x()), rng.Uniform(b.min.y(), b.max.y()),
              rng.Uniform(b.min.z(), b.max.z()));
}

// A TCP pose in M: approach (TCP z) within max_tilt of -z, uniform over
// that cap, random yaw about the approach.
Pose RandomTcpPose(const Aabb& volume, double max_tilt_rad, Rng& rng) {
  const double cos_tilt = rng.Uniform(std::cos(max_tilt_rad), 1.0);
  const double tilt = std::acos(std::clamp(cos_tilt, -1.0, 1.0));
  const double azimuth = rng.Uniform(-M_PI, M_PI);
  const double yaw = rng.Uniform(-M_PI, M_PI);
  const Vec3 tilt_axis(std::cos(azimuth), std::sin(azimuth), 0);
  Pose X_MT = Pose::Identity();
  X_MT.linear() = AxisAngle(tilt_axis, tilt) * AxisAngle(Vec3::UnitX(), M_PI) *
                  AxisAngle(Vec3::UnitZ(), yaw);
  X_MT.translation() = UniformIn(volume, rng);
  return X_MT;
}

}  // namespace

Pose DefaultRobotBasePose() { return RobotBenchmarkLayout().X_BM().inverse(); }

const char* ConfigKindName(ConfigKind kind) { return kind == ConfigKind::kIk ? "ik" : "random"; }

absl::StatusOr<std::unique_ptr<RobotConfigSampler>> RobotConfigSampler::Create(
    const panda::LinkCollisionModel& links, const ConfigSamplerOptions& options) {
  if (!ValidAabb(options.reach_volume_M) || !ValidAabb(options.target_volume_M))
    return absl::InvalidArgumentError("RobotConfigSampler: volumes need finite min < max");
  if (!(options.joint_noise >= 0) || !std::isfinite(options.joint_noise))
    return absl::InvalidArgumentError("RobotConfigSampler: joint_noise must be >= 0");
  if (!(options.max_tilt_deg >= 0 && options.max_tilt_deg <= 180))
    return absl::InvalidArgumentError("RobotConfigSampler: max_tilt_deg must be in [0, 180]");
  if (options.ik_restarts < 0 || options.max_draws < 1)
    return absl::InvalidArgumentError(
        "RobotConfigSampler: need ik_restarts >= 0 and max_draws >= 1");
  if (!options.X_MB.matrix().allFinite())
    return absl::InvalidArgumentError("RobotConfigSampler: non-finite base pose");
  SCN_ASSIGN_OR_RETURN(const panda::LinkPointClouds clouds,
                       panda::SampleLinkPointClouds(links, options.points_per_link,
                                                    options.link_cloud_seed));
  auto sampler = std::unique_ptr<RobotConfigSampler>(new RobotConfigSampler());
  sampler->options_ = options;
  for (const panda::LinkPointCloud& c : clouds) sampler->centroids_L_.push_back(c.centroid_L);
  return sampler;
}

bool RobotConfigSampler::Reaches(const panda::JointVector& q, double opening) const {
  Pose X_BF[panda::kNumFrames];
  panda::ForwardKinematics(q.data(), opening, X_BF);
  for (int l = 0; l < kNumLearnedLinks; ++l) {
    const Pose& X_BL = X_BF[panda::LinkFrameIndex(panda::kLearnedLinks[l])];
    const Vec3 p_M = options_.X_MB * (X_BL * centroids_L_[l]);
    if (options_.reach_volume_M.Contains(p_M)) return true;
  }
  return false;
}

absl::StatusOr<std::vector<RobotConfig>> RobotConfigSampler::Sample(ConfigKind kind, int n,
                                                                    Rng& rng) const {
  std::vector<RobotConfig> out;
  out.reserve(std::max(0, n));
  const Pose X_BM = options_.X_MB.inverse();
  panda::IkOptions ik;
  ik.max_restarts = options_.ik_restarts;
  const panda::JointVector ready = Eigen::Map<const panda::JointVector>(kReadyPose);
  const double max_tilt = options_.max_tilt_deg * M_PI / 180.0;
  for (int i = 0; i < n; ++i) {
    bool kept = false;
    for (int draw = 0; draw < options_.max_draws && !kept; ++draw) {
      RobotConfig c;
      c.kind = kind;
      if (kind == ConfigKind::kIk) {
        const Pose X_BT = X_BM * RandomTcpPose(options_.target_volume_M, max_tilt, rng);
        ik.random_seed = rng.NextU64();
        absl::StatusOr<panda::IkSolution> solved = panda::SolveIk(X_BT, ready, ik);
        if (!solved.ok()) continue;  // unreachable from this base: draw again
        c.q = solved->q;
        for (int j = 0; j < kNumJoints; ++j) c.q[j] += rng.Normal(0, options_.joint_noise);
        c.q = panda::ClampToLimits(c.q);
      } else {
        for (int j = 0; j < kNumJoints; ++j)
          c.q[j] = rng.Uniform(panda::kLowerLimits[j], panda::kUpperLimits[j]);
      }
      c.opening = rng.Uniform(0, panda::kMaxOpening);
      if (self_.Check(c.q).in_collision || !Reaches(c.q, c.opening)) continue;
      out.push_back(c);
      kept = true;
    }
    if (!kept)
      return absl::ResourceExhaustedError(absl::StrFormat(
          "RobotConfigSampler: no %s configuration reaching the volume in %d draws; is the "
          "base pose within reach of the table?",
          ConfigKindName(kind), options_.max_draws));
  }
  return out;
}

RobotGroundTruth::RobotGroundTruth(const panda::LinkCollisionModel& links) {
  for (panda::Link link : panda::kLearnedLinks)
    meshes_L_.push_back(CollisionMesh::Create(links.shape(link).mesh_L));
}

void RobotGroundTruth::Label(const CollisionScene& scene, const Pose& X_MB,
                             const RobotConfig& config, const CollisionMesh* held,
                             const Pose& X_HO, uint8_t* labels) const {
  Pose X_BF[panda::kNumFrames];
  panda::ForwardKinematics(config.q.data(), config.opening, X_BF);
  for (int l = 0; l < kNumLearnedLinks; ++l) {
    const Pose& X_BL = X_BF[panda::LinkFrameIndex(panda::kLearnedLinks[l])];
    labels[l] = scene.Collides(*meshes_L_[l], X_MB * X_BL) ? 1 : 0;
  }
  if (held != nullptr) {
    const Pose& X_BH = X_BF[static_cast<int>(panda::Frame::kHand)];
    labels[kNumLearnedLinks] = scene.Collides(*held, X_MB * X_BH * X_HO) ? 1 : 0;
  }
}

}  // namespace scn::benchmarks
