#include "core/robot/ik.h"

#include <Eigen/Cholesky>
#include <algorithm>
#include <cmath>
#include <limits>

#include "absl/strings/str_format.h"
#include "core/common/random.h"
#include "core/geometry/pose.h"
#include "core/robot/kinematics.h"

namespace scn::panda {
namespace {

// Rotation errors are weighted against position errors (m) with this factor
// in the least-squares step: 1 rad counts like 0.5 m, about the arm's reach,
// so neither term dominates far from the solution.
constexpr double kRotationWeight = 0.5;
// Damping floor added to the error-dependent damping E = |e|^2 / 2.
constexpr double kDampingFloor = 1e-5;
// Largest joint step per iteration (rad): keeps far-off steps in the region
// where the linearisation means something.
constexpr double kMaxStep = 0.4;
// An attempt is abandoned when its error has not dropped by kStallFactor
// within kStallWindow iterations.
constexpr int kStallWindow = 12;
constexpr double kStallFactor = 0.5;

struct Target {
  Mat3 R;
  Vec3 p;
};

// Rotation vector (axis * angle, angle in [0, pi]) of R_err, in B.
Vec3 RotationVector(const Mat3& R_err) {
  Eigen::Quaterniond qe(R_err);
  if (qe.w() < 0) qe.coeffs() = -qe.coeffs();
  const Vec3 v = qe.vec();
  const double s = v.norm();
  if (s < 1e-12) return 2.0 * v;  // small-angle limit
  return (2.0 * std::atan2(s, qe.w()) / s) * v;
}

struct AttemptResult {
  bool converged = false;
  int iterations = 0;
  double position_error = 0;
  double rotation_error = 0;
};

// Damped least squares from q (in-out), projected onto the limits.
AttemptResult Descend(const Target& target, const IkOptions& options, JointVector& q) {
  AttemptResult result;
  Pose X_BT;
  Jacobian J;
  double best_cost = std::numeric_limits<double>::infinity();
  int best_iteration = 0;
  for (int it = 0; it <= options.max_iterations; ++it) {
    TcpPoseAndJacobian(q.data(), &X_BT, &J);
    const Vec3 e_p = target.p - X_BT.translation();
    const Vec3 e_r = RotationVector(target.R * X_BT.linear().transpose());
    result.iterations = it;
    result.position_error = e_p.norm();
    result.rotation_error = e_r.norm();
    if (result.position_error < options.position_tolerance &&
        result.rotation_error < options.rotation_tolerance) {
      result.converged = true;
      return result;
    }
    if (it == options.max_iterations) break;
    Eigen::Matrix<double, 6, 1> e;
    e << e_p, kRotationWeight * e_r;
    const double cost = 0.5 * e.squaredNorm();
    if (cost < kStallFactor * best_cost) {
      best_cost = cost;
      best_iteration = it;
    } else if (it - best_iteration > kStallWindow) {
      break;
    }
    J.bottomRows<3>() *= kRotationWeight;
    Eigen::Matrix<double, 6, 6> A = J * J.transpose();
    A.diagonal().array() += cost + kDampingFloor;
    const Eigen::Matrix<double, 6, 1> y = A.llt().solve(e);
    JointVector dq = J.transpose() * y;
    const double largest = dq.cwiseAbs().maxCoeff();
    if (largest > kMaxStep) dq *= kMaxStep / largest;
    q += dq;
    for (int i = 0; i < kNumJoints; ++i) q[i] = std::clamp(q[i], kLowerLimits[i], kUpperLimits[i]);
  }
  return result;
}

}  // namespace

absl::StatusOr<IkSolution> SolveIk(const Pose& X_BT_target, const JointVector& seed,
                                   const IkOptions& options) {
  if (!X_BT_target.matrix().allFinite()) {
    return absl::InvalidArgumentError("SolveIk: target pose is not finite");
  }
  if (!seed.allFinite()) return absl::InvalidArgumentError("SolveIk: seed is not finite");
  const absl::Status rotation_ok = ValidateRotation(X_BT_target.linear(), 1e-4);
  if (!rotation_ok.ok()) {
    return absl::InvalidArgumentError(
        absl::StrFormat("SolveIk: target rotation: %s", rotation_ok.message()));
  }
  Target target;
  // Re-orthonormalise so that float-precision inputs converge to tolerance.
  target.R = Eigen::Quaterniond(X_BT_target.linear()).normalized().toRotationMatrix();
  target.p = X_BT_target.translation();

  const JointVector seed_clamped = ClampToLimits(seed);
  IkSolution best;
  double best_distance = std::numeric_limits<double>::infinity();
  int found = 0;
  int total_iterations = 0;
  Rng rng(options.random_seed);
  const int max_attempts = 1 + std::max(0, options.max_restarts);
  for (int attempt = 0; attempt < max_attempts; ++attempt) {
    JointVector q = seed_clamped;
    if (attempt > 0) {
      for (int i = 0; i < kNumJoints; ++i) q[i] = rng.Uniform(kLowerLimits[i], kUpperLimits[i]);
    }
    const AttemptResult r = Descend(target, options, q);
    total_iterations += r.iterations;
    if (!r.converged) continue;
    const double distance = (q - seed_clamped).norm();
    if (distance < best_distance) {
      best_distance = distance;
      best.q = q;
      best.position_error = r.position_error;
      best.rotation_error = r.rotation_error;
    }
    ++found;
    // A solution reached from the seed itself is the seed's local one.
    if (attempt == 0 || found >= std::max(1, options.solutions_to_compare)) {
      best.attempts = attempt + 1;
      break;
    }
  }
  if (found == 0) {
    return absl::NotFoundError(
        absl::StrFormat("SolveIk: no solution for target p = (%.4f, %.4f, %.4f) after %d attempts",
                        target.p.x(), target.p.y(), target.p.z(), max_attempts));
  }
  if (best.attempts == 0) best.attempts = max_attempts;
  best.iterations = total_iterations;
  return best;
}

}  // namespace scn::panda
