#include "core/robot/kinematics.h"

#include <algorithm>
#include <cmath>

#include "core/common/parallel_for.h"

namespace scn::panda {
namespace {

// Every Panda joint origin is a translation and a rotation about x by 0 or
// +-pi/2, so composing with it is a signed column swap; the chain is unrolled
// at compile time with these facts.
enum RollKind { kRollZero, kRollPlus, kRollMinus };

constexpr RollKind KindOf(const JointOrigin& o) {
  return o.rpy[0] > 1.0 ? kRollPlus : (o.rpy[0] < -1.0 ? kRollMinus : kRollZero);
}
constexpr bool IsSupportedOrigin(const JointOrigin& o) {
  return o.rpy[1] == 0.0 && o.rpy[2] == 0.0 &&
         (o.rpy[0] == 0.0 || o.rpy[0] == kHalfPi || o.rpy[0] == -kHalfPi);
}
static_assert(IsSupportedOrigin(kJointOrigins[0]) && IsSupportedOrigin(kJointOrigins[1]) &&
                  IsSupportedOrigin(kJointOrigins[2]) && IsSupportedOrigin(kJointOrigins[3]) &&
                  IsSupportedOrigin(kJointOrigins[4]) && IsSupportedOrigin(kJointOrigins[5]) &&
                  IsSupportedOrigin(kJointOrigins[6]),
              "the unrolled chain assumes origins rotate about x by 0 or +-pi/2");

// X_B(i) = X_B(i-1) * Origin(i) * Rz(q). R, t hold X_B(i-1) on entry.
template <int I>
inline void ApplyJoint(double q, Mat3& R, Vec3& t) {
  constexpr JointOrigin o = kJointOrigins[I];
  if constexpr (o.xyz[0] != 0.0) t.noalias() += o.xyz[0] * R.col(0);
  if constexpr (o.xyz[1] != 0.0) t.noalias() += o.xyz[1] * R.col(1);
  if constexpr (o.xyz[2] != 0.0) t.noalias() += o.xyz[2] * R.col(2);
  constexpr RollKind kind = KindOf(o);
  const Vec3 c0 = R.col(0);
  Vec3 c1, c2;
  if constexpr (kind == kRollPlus) {
    c1 = R.col(2);
    c2 = -R.col(1);
  } else if constexpr (kind == kRollMinus) {
    c1 = -R.col(2);
    c2 = R.col(1);
  } else {
    c1 = R.col(1);
    c2 = R.col(2);
  }
  const double s = std::sin(q), c = std::cos(q);
  R.col(0) = c * c0 + s * c1;
  R.col(1) = c * c1 - s * c0;
  R.col(2) = c2;
}

inline void Store(const Mat3& R, const Vec3& t, Pose* X) {
  auto& m = X->matrix();
  m.block<3, 3>(0, 0) = R;
  m.block<3, 1>(0, 3) = t;
  m(3, 0) = 0.0;
  m(3, 1) = 0.0;
  m(3, 2) = 0.0;
  m(3, 3) = 1.0;
}

// Runs the arm chain. Calls visit(i, R, t) with link i+1's pose (i = 0..6).
template <typename Visit>
inline void ArmChain(const double* q, Mat3& R, Vec3& t, Visit&& visit) {
  R.setIdentity();
  t.setZero();
  ApplyJoint<0>(q[0], R, t);
  visit(0, R, t);
  ApplyJoint<1>(q[1], R, t);
  visit(1, R, t);
  ApplyJoint<2>(q[2], R, t);
  visit(2, R, t);
  ApplyJoint<3>(q[3], R, t);
  visit(3, R, t);
  ApplyJoint<4>(q[4], R, t);
  visit(4, R, t);
  ApplyJoint<5>(q[5], R, t);
  visit(5, R, t);
  ApplyJoint<6>(q[6], R, t);
  visit(6, R, t);
}

// Hand orientation from link7/link8 orientation: R8 * Rz(kHandYaw).
inline void HandRotation(const Mat3& R8, Mat3& R_hand) {
  static const double c = std::cos(kHandYaw), s = std::sin(kHandYaw);
  R_hand.col(0) = c * R8.col(0) + s * R8.col(1);
  R_hand.col(1) = c * R8.col(1) - s * R8.col(0);
  R_hand.col(2) = R8.col(2);
}

inline void AllFrames(const double* q, double opening, Pose* X_BF) {
  Mat3 R;
  Vec3 t;
  ArmChain(q, R, t, [X_BF](int i, const Mat3& Ri, const Vec3& ti) { Store(Ri, ti, &X_BF[i]); });
  // link8 (flange): translation along link7 z.
  const Vec3 t8 = t + kFlangeOffset * R.col(2);
  Store(R, t8, &X_BF[static_cast<int>(Frame::kLink8)]);
  Mat3 Rh;
  HandRotation(R, Rh);
  Store(Rh, t8, &X_BF[static_cast<int>(Frame::kHand)]);
  Store(Rh, t8 + kTcpOffset * Rh.col(2), &X_BF[static_cast<int>(Frame::kTcp)]);
  const double d = 0.5 * std::clamp(opening, 0.0, kMaxOpening);
  const Vec3 t_finger = t8 + kFingerOriginZ * Rh.col(2);
  Store(Rh, t_finger + d * Rh.col(1), &X_BF[static_cast<int>(Frame::kLeftFinger)]);
  // Right finger: the left finger mirrored, Rz(pi), so x and y flip.
  Mat3 Rr;
  Rr.col(0) = -Rh.col(0);
  Rr.col(1) = -Rh.col(1);
  Rr.col(2) = Rh.col(2);
  Store(Rr, t_finger - d * Rh.col(1), &X_BF[static_cast<int>(Frame::kRightFinger)]);
}

// Batches below this size stay on the calling thread; larger ones run on
// core/common's shared pool, about four chunks a thread.
constexpr int64_t kParallelMinBatch = 4096;
int64_t BatchGrain(int64_t n) {
  return n < kParallelMinBatch ? n : GrainFor(n, 0, kParallelMinBatch / 4);
}

}  // namespace

void ForwardKinematics(const double* q, double opening, Pose* X_BF) { AllFrames(q, opening, X_BF); }

std::array<Pose, kNumFrames> ForwardKinematics(const JointVector& q, double opening) {
  std::array<Pose, kNumFrames> X_BF;
  AllFrames(q.data(), opening, X_BF.data());
  return X_BF;
}

void ForwardKinematicsBatch(const double* q, int64_t n, double opening, Pose* X_BF) {
  ParallelFor(n, BatchGrain(n), 0, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) AllFrames(q + i * kNumJoints, opening, X_BF + i * kNumFrames);
  });
}

void ForwardKinematicsBatch(const double* q, const double* openings, int64_t n, Pose* X_BF) {
  ParallelFor(n, BatchGrain(n), 0, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i)
      AllFrames(q + i * kNumJoints, openings[i], X_BF + i * kNumFrames);
  });
}

Pose TcpPose(const JointVector& q) {
  Pose X_BT;
  TcpPoseAndJacobian(q.data(), &X_BT, nullptr);
  return X_BT;
}

void TcpPoseAndJacobian(const double* q, Pose* X_BT, Jacobian* J_BT) {
  Mat3 R;
  Vec3 t;
  Vec3 z[kNumJoints], p[kNumJoints];
  ArmChain(q, R, t, [&z, &p](int i, const Mat3& Ri, const Vec3& ti) {
    z[i] = Ri.col(2);
    p[i] = ti;
  });
  // The hand yaw does not move the TCP, which lies on link7's z axis.
  const Vec3 p_tcp = t + (kFlangeOffset + kTcpOffset) * R.col(2);
  if (X_BT != nullptr) {
    Mat3 Rh;
    HandRotation(R, Rh);
    Store(Rh, p_tcp, X_BT);
  }
  if (J_BT != nullptr) {
    for (int i = 0; i < kNumJoints; ++i) {
      J_BT->block<3, 1>(0, i) = z[i].cross(p_tcp - p[i]);
      J_BT->block<3, 1>(3, i) = z[i];
    }
  }
}

Jacobian TcpJacobian(const JointVector& q) {
  Jacobian J;
  TcpPoseAndJacobian(q.data(), nullptr, &J);
  return J;
}

}  // namespace scn::panda
