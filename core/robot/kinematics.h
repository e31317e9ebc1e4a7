// Forward kinematics and the TCP Jacobian of the Franka Panda.
//
// Frames: B is the base (link0); X_BF is the pose of frame F (see
// panda::Frame) in B. Joint angles q are radians, row-major n x 7 double for
// batches; the finger opening is the total distance between the fingers in
// metres, clamped to [0, kMaxOpening]. No function here allocates or locks;
// all are safe to call concurrently. Joint limits are not checked here (see
// WithinLimits): kinematics is defined for any finite q.
#pragma once

#include <Eigen/Core>
#include <array>
#include <cstdint>

#include "core/geometry/types.h"
#include "core/robot/panda_model.h"

namespace scn::panda {

// The 6 x 7 geometric Jacobian of the TCP in B: rows 0-2 map joint rates to
// the TCP's linear velocity (m/s), rows 3-5 to its angular velocity (rad/s),
// both expressed in B.
using Jacobian = Eigen::Matrix<double, 6, kNumJoints>;

// All kNumFrames frames of one configuration, written to X_BF[0..11] in
// Frame order. q points at 7 joint angles.
void ForwardKinematics(const double* q, double opening, Pose* X_BF);
std::array<Pose, kNumFrames> ForwardKinematics(const JointVector& q, double opening = 0.0);

// Batched forward kinematics: q is row-major n x 7; X_BF (caller-owned,
// n * kNumFrames poses) receives row-major n x kNumFrames poses, config i's
// frame f at X_BF[i * kNumFrames + f]. One opening for all configurations,
// or (second form) one per configuration (n values). Large batches run on
// core/common's shared pool (parallel_for.h).
void ForwardKinematicsBatch(const double* q, int64_t n, double opening, Pose* X_BF);
void ForwardKinematicsBatch(const double* q, const double* openings, int64_t n, Pose* X_BF);

// X_BT: the TCP pose only (cheaper than all frames).
Pose TcpPose(const JointVector& q);

// The TCP pose and its geometric Jacobian at q (7 values). Either output
// may be null.
void TcpPoseAndJacobian(const double* q, Pose* X_BT, Jacobian* J_BT);
Jacobian TcpJacobian(const JointVector& q);

}  // namespace scn::panda
