#include "core/world/workcell_layout.h"

#include <cmath>

#include "core/geometry/pose.h"

namespace scn {

Pose WorkcellLayout::DefaultBasePose_W() {
  Pose X_WB = Pose::Identity();
  X_WB.linear() = AxisAngle(Vec3::UnitZ(), M_PI);
  X_WB.translation() = Vec3(0.62, 0.0, 0.0);
  return X_WB;
}

Vec3 WorkcellLayout::TableCenter_B() const {
  return X_WB.inverse() * Vec3(table.center_x_W_m, table.center_y_W_m, 0.0);
}

Pose WorkcellLayout::X_BM() const {
  return Pose(Eigen::Translation3d(TableCenter_B()));
}

WorkcellLayout DefaultWorkcellLayout() { return WorkcellLayout(); }

WorkcellLayout RobotBenchmarkLayout() {
  // The base at (-0.6, 0, 0) in the volume's frame with its axes: in W
  // (the table frame, the volume centred on it) the same pose.
  WorkcellLayout layout;
  layout.X_WB = Pose(Eigen::Translation3d(-0.6, 0.0, 0.0));
  return layout;
}

}  // namespace scn
