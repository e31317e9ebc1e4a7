#include "core/world/queries.h"

#include "core/geometry/pose.h"

namespace scn {

Pose PoseFromRow(const PoseArray& poses, int64_t i) {
  const Eigen::Quaterniond q(poses(i, 3), poses(i, 4), poses(i, 5), poses(i, 6));
  return MakePose(q.normalized().toRotationMatrix(),
                  Vec3(poses(i, 0), poses(i, 1), poses(i, 2)));
}

void SetPoseRow(const Pose& X, int64_t i, PoseArray* poses) {
  Eigen::Quaterniond q(X.linear());
  q.normalize();
  if (q.w() < 0) q.coeffs() *= -1;  // canonical sign: w >= 0
  const Vec3 t = X.translation();
  (*poses)(i, 0) = static_cast<float>(t.x());
  (*poses)(i, 1) = static_cast<float>(t.y());
  (*poses)(i, 2) = static_cast<float>(t.z());
  (*poses)(i, 3) = static_cast<float>(q.w());
  (*poses)(i, 4) = static_cast<float>(q.x());
  (*poses)(i, 5) = static_cast<float>(q.y());
  (*poses)(i, 6) = static_cast<float>(q.z());
}

PoseArray GenerateTrajectoryQueries(const SceneVolume& volume, const QueryOptions& options,
                                    Rng& rng) {
  const int T = options.num_trajectories, P = options.poses_per_trajectory;
  PoseArray poses(static_cast<int64_t>(T) * P, 7);
  auto random_point = [&]() {
    return Vec3(rng.Uniform(volume.lower.x(), volume.upper.x()),
                rng.Uniform(volume.lower.y(), volume.upper.y()),
                rng.Uniform(volume.lower.z(), volume.upper.z()));
  };
  for (int traj = 0; traj < T; ++traj) {
    const Vec3 t0 = random_point(), t1 = random_point();
    const Mat3 R0 = RandomRotation(rng), R1 = RandomRotation(rng);
    for (int k = 0; k < P; ++k) {
      const double s = P > 1 ? static_cast<double>(k) / (P - 1) : 0.0;
      SetPoseRow(MakePose(Slerp(R0, R1, s), (1 - s) * t0 + s * t1),
                 static_cast<int64_t>(traj) * P + k, &poses);
    }
  }
  return poses;
}

}  // namespace scn
