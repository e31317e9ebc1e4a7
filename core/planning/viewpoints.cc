#include "core/planning/viewpoints.h"

#include <cmath>

#include "core/geometry/pose.h"

namespace scn::planning {

Pose ViewpointCamera_B(const Vec3& centroid_B, const Vec3& camera_B, int k,
                       const ViewpointOptions& o) {
  // The external camera's line of sight through the centroid, horizontal:
  // the unseen faces turn along it.
  Vec3 away = centroid_B - camera_B;
  away.z() = 0;
  if (away.norm() < 1e-9) away = Vec3::UnitX();
  away.normalize();
  const int step = (k + 1) / 2;
  const double azimuth =
      std::atan2(away.y(), away.x()) + (k % 2 == 1 ? 1.0 : -1.0) * step * o.spread_rad;
  const Vec3 horizontal(std::cos(azimuth), std::sin(azimuth), 0);
  const Vec3 p_BC = centroid_B + o.distance_m * (std::cos(o.elevation_rad) * horizontal +
                                                 std::sin(o.elevation_rad) * Vec3::UnitZ());
  const Vec3 z = (centroid_B - p_BC).normalized();     // optical axis
  const Vec3 x = Vec3::UnitZ().cross(z).normalized();  // horizontal image rows
  const Vec3 y = z.cross(x);                           // image down, toward the table
  Pose X_BC = Pose::Identity();
  X_BC.linear().col(0) = x;
  X_BC.linear().col(1) = y;
  X_BC.linear().col(2) = z;
  X_BC.translation() = p_BC;
  return X_BC;
}

std::vector<panda::JointVector> ViewpointConfigurations(const Vec3& centroid_B,
                                                        const Vec3& camera_B, int k,
                                                        const Pose& X_HC,
                                                        const panda::JointVector& q_seed,
                                                        const ViewpointOptions& o) {
  const Pose X_BC = ViewpointCamera_B(centroid_B, camera_B, k, o);
  Pose X_HT = Pose::Identity();  // the TCP the IK solves for, kTcpOffset along the hand's z
  X_HT.translation() = Vec3(0, 0, panda::kTcpOffset);
  std::vector<panda::JointVector> out;
  for (double roll : {0.0, M_PI, M_PI / 2, -M_PI / 2}) {
    Pose X_CC = Pose::Identity();
    X_CC.linear() = AxisAngle(Vec3::UnitZ(), roll);
    const Pose X_BH = X_BC * X_CC * X_HC.inverse();
    absl::StatusOr<panda::IkSolution> ik = panda::SolveIk(X_BH * X_HT, q_seed, o.ik);
    if (ik.ok()) out.push_back(ik->q);
  }
  return out;
}

}  // namespace scn::planning
