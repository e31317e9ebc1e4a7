#include "core/planning/tcp_line.h"

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/robot/ik.h"
#include "core/robot/kinematics.h"

namespace scn::planning {

absl::StatusOr<std::vector<panda::JointVector>> StraightTcpLine(
    const panda::JointVector& q, const Vec3& delta_B, int n,
    std::vector<panda::JointVector>* solved) {
  if (n < 1 || !q.allFinite() || !delta_B.allFinite()) {
    return absl::InvalidArgumentError("StraightTcpLine: n >= 1 and a finite q and delta");
  }
  // A waypoint this far (any joint) from the one before left the line's
  // branch (a wrist flip): the move between them would not be straight.
  constexpr double kMaxJointStep = 0.3;  // rad
  const Pose X_BT0 = panda::TcpPose(q);
  panda::IkOptions ik;
  // The seed's attempt can stall against a joint limit on a reachable
  // point; a few restarts find it, and the step test keeps only solutions
  // next to the previous waypoint.
  ik.max_restarts = 10;
  std::vector<panda::JointVector> out;
  panda::JointVector prev = q;
  for (int k = 1; k <= n; ++k) {
    Pose X_BT = X_BT0;
    X_BT.translation() += delta_B * (static_cast<double>(k) / n);
    absl::StatusOr<panda::IkSolution> sol = panda::SolveIk(X_BT, prev, ik);
    absl::Status why = sol.status();
    if (sol.ok() && (sol->q - prev).cwiseAbs().maxCoeff() > kMaxJointStep) {
      why = absl::NotFoundError(absl::StrFormat(
          "straight TCP move: waypoint %d of %d jumps %.2f rad from the one before", k, n,
          (sol->q - prev).cwiseAbs().maxCoeff()));
    }
    if (!why.ok()) {
      if (solved != nullptr) *solved = std::move(out);
      return why;
    }
    out.push_back(sol->q);
    prev = sol->q;
  }
  return out;
}

std::vector<panda::JointVector> JointChord(const panda::JointVector& q_from,
                                           const panda::JointVector& q_to, int n) {
  std::vector<panda::JointVector> out;
  for (int k = 1; k <= n; ++k)
    out.push_back(q_from + (q_to - q_from) * (static_cast<double>(k) / n));
  return out;
}

absl::StatusOr<std::vector<panda::JointVector>> TcpLineOrChord(const panda::JointVector& q,
                                                               const Vec3& delta_B, int n,
                                                               std::string* cut_short) {
  std::vector<panda::JointVector> solved;
  auto line = StraightTcpLine(q, delta_B, n, &solved);
  if (line.ok() || line.status().code() == absl::StatusCode::kInvalidArgument) return line;
  // The line as far as it has IK: a lift cut short still clears the table
  // and the neighbours, and the placement's MPPI starts from there.
  if (!solved.empty()) {
    if (cut_short != nullptr) {
      *cut_short = absl::StrCat("cut short after ", solved.size(), " of ", n, " waypoints (",
                                line.status().message(), ")");
    }
    return solved;
  }
  // The joint-space chord to the end's IK (seeded by q, no restarts: a
  // solution near q): straight at both ends only, but it may exist where
  // the line's first waypoint had no IK near q.
  Pose X_BT = panda::TcpPose(q);
  X_BT.translation() += delta_B;
  panda::IkOptions ik;
  ik.max_restarts = 0;
  absl::StatusOr<panda::IkSolution> end = panda::SolveIk(X_BT, q, ik);
  if (!end.ok()) {
    return absl::NotFoundError(
        absl::StrCat(line.status().message(), "; the end: ", end.status().message()));
  }
  return JointChord(q, end->q, n);
}

}  // namespace scn::planning
