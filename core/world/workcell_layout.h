// The workcell's fixed geometry, written once: where the robot base stands,
// the table, and where a checker's scene volume sits relative to the base.
// The simulator, the synthetic frames, the dataset scenes and the tools read
// it from here; the planner asks the robot driver for the base (RobotInfo's
// X_WB) and perceives the table top, so that a real cell with another
// mounting needs no change of code.
//
// Frames: W the world frame, which is the table frame: the table top's
// centre at the origin, z up. B the robot base (link0). M a checker's scene
// volume (the model frame of core/world's SceneVolume), centred on the
// table top with the axes of B. Units: metres, radians.
#pragma once

#include "core/geometry/types.h"

namespace scn {

// The table: a box whose top face is at z = 0 in W.
struct TableLayout {
  double center_x_W_m = 0, center_y_W_m = 0;  // centre of the top face
  double size_x_m = 1.0, size_y_m = 1.6;
  // The one thickness of the table for every use (the simulator's contacts
  // and the dataset's labels alike).
  double thickness_m = 0.05;
};

struct WorkcellLayout {
  // The base in W: beside the table's +x edge, facing -x toward the table,
  // link0 on a stand flush with the table top.
  Pose X_WB = DefaultBasePose_W();
  TableLayout table;

  // The table top's centre in B.
  Vec3 TableCenter_B() const;
  // The checker's scene volume in B: centred on the table top, with the
  // axes of B (so that X_MB puts the base at -x of the volume's centre).
  Pose X_BM() const;

  static Pose DefaultBasePose_W();
};

// The workcell the simulator, the main job and the deployment use.
WorkcellLayout DefaultWorkcellLayout();

// The robot benchmark's layout (core/benchmarks/robot_configs.h): the base
// 0.6 m behind the scene volume's centre, facing it, the paper's
// arrangement of the configuration benchmark; its published figures
// (docs/benchmarks.md) are for this one, so it stays beside the default
// rather than moving with it.
WorkcellLayout RobotBenchmarkLayout();

}  // namespace scn
