#include "core/perception/tabletop_frame.h"

#include <algorithm>
#include <numeric>

#include "core/common/random.h"
#include "core/geometry/pose.h"
#include "core/perception/robot_filter.h"
#include "core/robot/ik.h"
#include "core/world/collision.h"
#include "core/world/renderer.h"
#include "core/world/scene.h"

namespace scn::perception {
namespace {

constexpr int kMaxObjects = 12;
// Slots on the layout's 1.0 x 1.6 m table: three rows (x) by four columns (y), clear
// of the strip y ~ 0 under the robot's arm so the arm hides no object.
constexpr double kSlotX[3] = {-0.3, -0.05, 0.2};
constexpr double kSlotY[4] = {-0.55, -0.27, 0.27, 0.55};
// Objects are redrawn until their footprint leaves this gap (m) to every
// other one, far above the clustering tolerance.
constexpr double kMinGap = 0.05;
constexpr int kDrawsPerSlot = 20;

double BoxGap(const Aabb& a, const Aabb& b) {
  const Vec3 gap = (a.min - b.max).cwiseMax(b.min - a.max);
  return std::max(gap.x(), gap.y());
}

}  // namespace

absl::StatusOr<TabletopFrame> RenderTabletopFrame(const ObjectSource& source,
                                                  const panda::LinkCollisionModel& links,
                                                  const TabletopFrameOptions& options) {
  if (options.num_objects < 1 || options.num_objects > kMaxObjects) {
    return absl::InvalidArgumentError("RenderTabletopFrame: num_objects must be in [1, 12]");
  }
  Rng rng(options.seed);
  TabletopFrame out;
  out.X_WB = options.X_WB;

  // Objects: a random subset of the slots, jittered, redrawn while too close.
  std::vector<int> slots(kMaxObjects);
  std::iota(slots.begin(), slots.end(), 0);
  for (int i = kMaxObjects - 1; i > 0; --i) std::swap(slots[i], slots[rng.UniformInt(0, i)]);
  std::vector<Aabb> placed;
  for (int s = 0; s < kMaxObjects && int(out.objects.size()) < options.num_objects; ++s) {
    const double x0 = kSlotX[slots[s] / 4], y0 = kSlotY[slots[s] % 4];
    for (int attempt = 0; attempt < kDrawsPerSlot; ++attempt) {
      absl::StatusOr<std::shared_ptr<const ObjectModel>> model = source.Sample(rng);
      if (!model.ok()) return model.status();
      const Pose X_WO = SampleRestingPose(**model, x0 + rng.Uniform(-0.03, 0.03),
                                          y0 + rng.Uniform(-0.03, 0.03), rng);
      const Aabb box = TransformBounds(X_WO, (*model)->bounds_O);
      bool ok = box.min.x() > -0.48 && box.max.x() < 0.48 && box.min.y() > -0.78 &&
                box.max.y() < 0.78 && std::abs(box.center().y()) > 0.1;
      for (const Aabb& other : placed) ok = ok && BoxGap(box, other) >= kMinGap;
      if (!ok) continue;
      placed.push_back(box);
      out.objects.push_back(*model);
      out.X_WO.push_back(X_WO);
      break;
    }
  }

  // The robot's joint state: given, or the TCP pointing down at the target.
  panda::JointVector q;
  if (options.q.has_value()) {
    q = *options.q;
  } else {
    Pose X_WT = Pose::Identity();
    X_WT.linear() = AxisAngle(Vec3::UnitX(), M_PI);  // TCP z axis down
    X_WT.translation() = options.tcp_target_W;
    const panda::JointVector seed(0, -0.785, 0, -2.356, 0, 1.571, 0.785);
    absl::StatusOr<panda::IkSolution> ik = panda::SolveIk(options.X_WB.inverse() * X_WT, seed);
    if (!ik.ok()) return absl::NotFoundError("RenderTabletopFrame: IK: " + ik.status().ToString());
    q = ik->q;
  }

  DepthRenderer renderer;
  const TableLayout table = DefaultWorkcellLayout().table;
  out.table_segment =
      renderer.AddMesh(MakeTableMesh(table.size_x_m, table.size_y_m, table.thickness_m));
  out.floor_segment = renderer.AddMesh(
      TransformMesh(Pose(Eigen::Translation3d(0, 0, -0.76)), MakeBoxMesh(Vec3(6, 6, 0.02))));
  for (size_t i = 0; i < out.objects.size(); ++i) {
    out.object_segment.push_back(renderer.AddMesh(TransformMesh(out.X_WO[i], out.objects[i]->mesh_O)));
  }
  out.link_segment.fill(-1);
  const std::array<Pose, panda::kNumLinks> X_BL = LinkPoses(q, options.finger_opening_m);
  for (int l = 0; l < panda::kNumLinks; ++l) {
    out.link_mesh_B[l] = TransformMesh(X_BL[l], links.shape(static_cast<panda::Link>(l)).mesh_L);
    if (options.render_robot) {
      out.link_segment[l] = renderer.AddMesh(TransformMesh(options.X_WB, out.link_mesh_B[l]));
    }
  }

  out.camera_W = MakeCamera(options.camera_azimuth, options.camera_elevation,
                            options.camera_distance, Vec3::Zero());
  out.camera_W.intrinsics = options.intrinsics;
  out.rendered = renderer.Render(out.camera_W, /*threads=*/0);
  if (options.noise.has_value()) {
    Rng noise_rng(options.seed ^ 0x9e3779b97f4a7c15ull);
    AddDepthNoise(&out.rendered, *options.noise, noise_rng);
  }

  const Pose X_BW = options.X_WB.inverse();
  out.frame.intrinsics = options.intrinsics;
  out.frame.depth_m = out.rendered.depth;
  out.frame.X_BC = X_BW * out.camera_W.X_WC;
  out.frame.q = q;
  out.frame.finger_opening_m = options.finger_opening_m;
  // Table top z_W = 0: n_B = R_BW z_W, and n_W . p_W = 0 with p_W = X_WB p_B.
  out.table_B.normal_B = X_BW.linear() * Vec3::UnitZ();
  out.table_B.offset_m = Vec3::UnitZ().dot(options.X_WB.translation());
  return out;
}

}  // namespace scn::perception
