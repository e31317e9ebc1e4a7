// Hand-made workcells for the simulator's rule tests.
#pragma once

#include <gtest/gtest.h>

#include <memory>

#include "core/common/status.h"
#include "core/geometry/pose.h"
#include "core/robot/kinematics.h"
#include "core/sim/workcell.h"
#include "core/world/shapes.h"

namespace scn::sim::testing {

inline std::unique_ptr<Workcell> EmptyWorkcell(WorkcellOptions options = {}) {
  auto wc = Workcell::Create(options);
  SCN_CHECK(wc.ok());
  (*wc)->ClearScene();
  return std::move(*wc);
}

inline std::shared_ptr<const ObjectModel> BoxModel(const Vec3& size) {
  auto model = MakeObjectFromMesh(MakeBoxMesh(size), "test-box", "");
  SCN_CHECK(model.ok());
  return *model;
}

// World pose of the hand at configuration q.
inline Pose HandPose_W(const Workcell& wc, const panda::JointVector& q) {
  return wc.X_WB() * panda::ForwardKinematics(q)[static_cast<int>(panda::Frame::kHand)];
}
inline Pose TcpPose_W(const Workcell& wc, const panda::JointVector& q) {
  return wc.X_WB() * panda::TcpPose(q);
}

inline panda::JointVector Joint1Offset(double dq1) {
  panda::JointVector q = Workcell::StartConfiguration();
  q[0] += dq1;
  return q;
}

}  // namespace scn::sim::testing
