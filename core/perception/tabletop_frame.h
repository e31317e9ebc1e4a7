// A seeded synthetic depth frame of a Panda workcell for perception tests and
// the perception benchmark: a table with a few procedural objects set well
// apart, a floor below, the robot standing at the table's far edge with its
// hand over the table, rendered by core/world's DepthRenderer with the
// robot's link meshes in the picture. The ground truth (segment ids, poses,
// the true plane) is for tests only; perception sees only `frame`.
#pragma once

#include <array>
#include <memory>
#include <optional>
#include <vector>

#include "absl/status/statusor.h"
#include "core/perception/depth_to_cloud.h"
#include "core/perception/table_plane.h"
#include "core/robot/link_geometry.h"
#include "core/world/camera.h"
#include "core/world/shapes.h"
#include "core/world/workcell_layout.h"

namespace scn::perception {

struct TabletopFrameOptions {
  uint64_t seed = 1;
  int num_objects = 5;  // 1..12, each in its own slot of a grid on the table
  // Camera looking at the table centre (core/world MakeCamera's arguments).
  double camera_azimuth = 0.0, camera_elevation = 0.8, camera_distance = 1.7;
  CameraIntrinsics intrinsics;  // 640 x 480 by default
  // The robot base B in the world W (table top z = 0): the workcell
  // layout's, at the table's far edge, facing the camera.
  Pose X_WB = DefaultWorkcellLayout().X_WB;
  // Joint state; unset: IK for the TCP pointing straight down at tcp_target_W.
  std::optional<panda::JointVector> q;
  Vec3 tcp_target_W{0.2, 0.0, 0.2};
  double finger_opening_m = 0.04;
  bool render_robot = true;
  std::optional<DepthNoiseOptions> noise;  // unset: noise-free depth
};

struct TabletopFrame {
  DepthFrame frame;  // what perception gets
  // Ground truth, for tests.
  Pose X_WB;
  Camera camera_W;
  DepthImage rendered;  // depth (with noise, if any) and segment ids
  int table_segment = -1;
  int floor_segment = -1;
  std::vector<int> object_segment;  // per object
  std::vector<std::shared_ptr<const ObjectModel>> objects;
  std::vector<Pose> X_WO;
  std::array<int, panda::kNumLinks> link_segment{};  // -1 when not rendered
  std::array<TriangleMesh, panda::kNumLinks> link_mesh_B;  // the rendered link surfaces
  Plane table_B;  // the true table top in B
};

// Errors: InvalidArgument for num_objects outside [1, 12]; NotFound when the
// IK for the default hand pose fails; object generation errors.
absl::StatusOr<TabletopFrame> RenderTabletopFrame(const ObjectSource& source,
                                                  const panda::LinkCollisionModel& links,
                                                  const TabletopFrameOptions& options = {});

}  // namespace scn::perception
