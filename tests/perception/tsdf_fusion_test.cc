#include "core/perception/tsdf_fusion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <memory>
#include <vector>

#include "core/common/status.h"
#include "core/perception/fused_target.h"
#include "core/planning/viewpoints.h"
#include "core/sim/capture_frame.h"
#include "core/sim/workcell.h"
#include "core/world/collision.h"
#include "core/world/shapes.h"

namespace scn::perception {
namespace {

// Frames rendered by the simulated workcell: the external camera, and the
// wrist camera at the planner's first viewpoint of the object (the side the
// external camera does not see).
struct Views {
  DepthFrame external, wrist;
  sim::DepthCapture external_capture, wrist_capture;
  Pose X_WB;
  Pose X_WO;  // the object
  Pose X_WN;  // the neighbour, if any
};

const panda::LinkCollisionModel& Links() {
  static const auto* links = new panda::LinkCollisionModel(panda::LinkCollisionModel::BuiltIn());
  return *links;
}

std::shared_ptr<const ObjectModel> Model(TriangleMesh mesh) {
  auto m = MakeObjectFromMesh(std::move(mesh), "test-object", "");
  SCN_CHECK(m.ok());
  return *m;
}

// One object at the reachable region's centre; both views taken with the
// arm at the viewpoint, so the arm is in the external picture too.
// With a neighbour, it stands `neighbour_offset_W` from the object.
Views Render(std::shared_ptr<const ObjectModel> model,
             std::shared_ptr<const ObjectModel> neighbour = nullptr,
             const Vec3& neighbour_offset_W = Vec3::Zero()) {
  auto wc = sim::Workcell::Create({});
  SCN_CHECK(wc.ok());
  (*wc)->ClearScene();
  Views v;
  v.X_WB = (*wc)->X_WB();
  v.X_WO = Pose::Identity();
  v.X_WO.translation() = Vec3(0.1, 0.05, -model->bounds_O.min.z());
  (*wc)->AddObject(model, v.X_WO);
  if (neighbour) {
    v.X_WN = Pose::Identity();
    v.X_WN.translation() = v.X_WO.translation() + neighbour_offset_W;
    v.X_WN.translation().z() = -neighbour->bounds_O.min.z();
    (*wc)->AddObject(neighbour, v.X_WN);
  }
  const Vec3 centroid_B = v.X_WB.inverse() * v.X_WO.translation();
  const Vec3 camera_B = v.X_WB.inverse() * (*wc)->camera().X_WC.translation();
  const std::vector<panda::JointVector> q = planning::ViewpointConfigurations(
      centroid_B, camera_B, 0, sim::Workcell::X_HC(), sim::Workcell::StartConfiguration());
  SCN_CHECK(!q.empty());
  SCN_CHECK((*wc)->SetJointPositions(q[0]).ok());
  v.external_capture = (*wc)->CaptureDepth();
  v.wrist_capture = (*wc)->CaptureWristDepth();
  v.external = sim::ToPerceptionFrame(v.external_capture, v.X_WB);
  v.wrist = sim::ToPerceptionFrame(v.wrist_capture, v.X_WB);
  return v;
}

// The object's box in B, grown by 4 cm, from the table up.
TsdfOptions ObjectVolume(const Views& v, const ObjectModel& model) {
  TsdfOptions o;
  const Aabb box_B = TransformBounds(v.X_WB.inverse() * v.X_WO, model.bounds_O);
  o.box_B.min = box_B.min - Vec3(0.04, 0.04, 0.01);  // the table top just inside
  o.box_B.max = box_B.max + Vec3(0.04, 0.04, 0.04);
  return o;
}

FusedSurface Fuse(const Views& v, const TsdfOptions& o, bool with_wrist) {
  auto volume = TsdfVolume::Create(o);
  SCN_CHECK(volume.ok());
  auto s1 = IntegrateWithoutRobot(v.external, Links(), {}, &*volume);
  EXPECT_TRUE(s1.ok()) << s1.status();
  if (with_wrist) {
    auto s2 = IntegrateWithoutRobot(v.wrist, Links(), {}, &*volume);
    EXPECT_TRUE(s2.ok()) << s2.status();
  }
  auto surface = volume->ExtractSurface();
  SCN_CHECK(surface.ok());
  return *std::move(surface);
}

// Both views fused over o, and the target out of the fused surface.
absl::StatusOr<FusedTarget> FuseTarget(const Views& v, const TsdfOptions& o) {
  SCN_ASSIGN_OR_RETURN(TsdfVolume volume, TsdfVolume::Create(o));
  SCN_RETURN_IF_ERROR(IntegrateWithoutRobot(v.external, Links(), {}, &volume).status());
  SCN_RETURN_IF_ERROR(IntegrateWithoutRobot(v.wrist, Links(), {}, &volume).status());
  SCN_ASSIGN_OR_RETURN(FusedSurface surface, volume.ExtractSurface());
  Plane table_B;
  table_B.normal_B = v.X_WB.inverse().linear() * Vec3::UnitZ();
  table_B.offset_m = Vec3::UnitZ().dot(v.X_WB.translation());
  return FusedTargetSurface(surface, volume, table_B, v.X_WB.inverse() * v.X_WO.translation());
}

// Signed distance (m) to an axis-aligned box of half sizes h about the origin.
double BoxDistance(const Vec3& p, const Vec3& h) {
  const Vec3 q = p.cwiseAbs() - h;
  return q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0);
}

double Quantile(std::vector<double> v, double q) {
  if (v.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::sort(v.begin(), v.end());
  return v[size_t(q * double(v.size() - 1))];
}

// Two views of a box fuse into one surface: the points above the table lie
// on the true box within 2 mm (95%), and the face only the wrist camera
// sees is there, with the faces both cameras see not doubled.
TEST(TsdfFusionTest, TwoViewsOfABoxFuseIntoOneSurface) {
  const Vec3 size(0.06, 0.10, 0.08);
  const auto model = Model(MakeBoxMesh(size));
  const Views v = Render(model);
  const TsdfOptions o = ObjectVolume(v, *model);
  const FusedSurface s = Fuse(v, o, /*with_wrist=*/true);
  const Pose X_OB = v.X_WO.inverse() * v.X_WB;
  std::vector<double> distance, face_distance;  // every point; the faces 6 mm from an edge
  int64_t two_views = 0;
  for (int64_t i = 0; i < s.points_B.rows(); ++i) {
    const Vec3 p_O = X_OB * s.points_B.row(i).transpose().cast<double>();
    if (p_O.z() < -0.5 * size.z() + 0.006) continue;  // the table's own crossing
    distance.push_back(std::abs(BoxDistance(p_O, 0.5 * size)));
    const Vec3 inner = (0.5 * size).array() - p_O.cwiseAbs().array();
    int near_edges = 0;
    for (int a = 0; a < 3; ++a) near_edges += inner[a] < 0.006 ? 1 : 0;
    if (near_edges < 2) face_distance.push_back(distance.back());
    two_views += s.num_views[size_t(i)] >= 2 ? 1 : 0;
  }
  const double p50 = Quantile(distance, 0.5), p95 = Quantile(distance, 0.95);
  std::printf(
      "box: %zu fused points, %lld seen by both views, |distance| median %.2f mm, "
      "95%% %.2f mm, 99%% %.2f mm; on the faces 95%% %.2f mm, max %.2f mm\n",
      distance.size(), (long long)two_views, 1e3 * p50, 1e3 * p95, 1e3 * Quantile(distance, 0.99),
      1e3 * Quantile(face_distance, 0.95), 1e3 * Quantile(face_distance, 1.0));
  ASSERT_GT(distance.size(), 1000u);
  EXPECT_LT(p95, 0.002);
  EXPECT_LT(p50, 0.001);
  EXPECT_LT(Quantile(face_distance, 0.95), 0.0015);
  EXPECT_GT(two_views, 200);  // the top is seen by both, fused into one layer
}

// A cylinder's far side (from the external camera) holds no measured point
// after the external view, and is measured, on the true radius, after the
// wrist view.
TEST(TsdfFusionTest, CylinderFarSideMeasuredAfterSecondView) {
  const double radius = 0.035, height = 0.12;
  const auto model =
      Model(RevolveProfile({{0, 0}, {radius, 0}, {radius, height}, {0, height}}, 64));
  const Views v = Render(model);
  const TsdfOptions o = ObjectVolume(v, *model);
  const Pose X_OB = v.X_WO.inverse() * v.X_WB;
  // The horizontal direction from the object toward the external camera, in O.
  Vec3 toward_camera_O = X_OB * v.external.X_BC.translation();
  toward_camera_O.z() = 0;
  toward_camera_O.normalize();
  auto far_side = [&](const FusedSurface& s, std::vector<double>* radial_error) {
    int64_t n = 0;
    for (int64_t i = 0; i < s.points_B.rows(); ++i) {
      const Vec3 p_O = X_OB * s.points_B.row(i).transpose().cast<double>();
      const Vec3 r(p_O.x(), p_O.y(), 0);
      // The wall (not the caps), on the half facing away from the camera by 45 deg or more.
      if (std::abs(p_O.z()) > 0.5 * height - 0.01 || r.norm() < 0.5 * radius) continue;
      if (r.normalized().dot(toward_camera_O) > -std::cos(M_PI / 4)) continue;
      ++n;
      if (radial_error != nullptr) radial_error->push_back(std::abs(r.norm() - radius));
    }
    return n;
  };
  const int64_t before = far_side(Fuse(v, o, /*with_wrist=*/false), nullptr);
  std::vector<double> error;
  const int64_t after = far_side(Fuse(v, o, /*with_wrist=*/true), &error);
  std::printf(
      "cylinder far side: %lld points after the external view, %lld after the wrist "
      "view, radial error 95%% %.2f mm\n",
      (long long)before, (long long)after, 1e3 * Quantile(error, 0.95));
  EXPECT_EQ(before, 0);
  EXPECT_GT(after, 300);
  EXPECT_LT(Quantile(error, 0.95), 0.002);

  // The target out of the fused surface keeps shape completion only where
  // no view saw: most of the far side is measured, little is inferred.
  auto target = FuseTarget(v, o);
  ASSERT_TRUE(target.ok()) << target.status();
  EXPECT_GT(target->num_multi_view, 100);
  EXPECT_GT(target->num_inferred_dropped, target->inferred_points_B.rows());
}

// The fused points that are not the target are its neighbours: they lie
// on the neighbour box (95% within 3 mm), none on the target, and none of
// the target's points on the neighbour.
TEST(TsdfFusionTest, FusedPointsBesideTheTargetAreItsNeighbours) {
  const Vec3 size(0.06, 0.05, 0.08), neighbour_size(0.05, 0.05, 0.10);
  const auto model = Model(MakeBoxMesh(size));
  const auto neighbour = Model(MakeBoxMesh(neighbour_size));
  const Views v = Render(model, neighbour, Vec3(0, 0.11, 0));
  TsdfOptions o = ObjectVolume(v, *model);
  o.box_B.max.y() += 0.12;  // the neighbour inside the looks' volume too
  o.box_B.min.y() -= 0.12;
  o.box_B.max.x() += 0.12;
  o.box_B.min.x() -= 0.12;
  auto target = FuseTarget(v, o);
  ASSERT_TRUE(target.ok()) << target.status();
  ASSERT_GT(target->others_B.rows(), 200);
  const Pose X_OB = v.X_WO.inverse() * v.X_WB, X_NB = v.X_WN.inverse() * v.X_WB;
  std::vector<double> on_neighbour;
  int64_t on_target = 0;
  for (int64_t i = 0; i < target->others_B.rows(); ++i) {
    const Vec3 p_B = target->others_B.row(i).transpose().cast<double>();
    on_neighbour.push_back(std::abs(BoxDistance(X_NB * p_B, neighbour_size / 2)));
    on_target += std::abs(BoxDistance(X_OB * p_B, size / 2)) < 0.003 ? 1 : 0;
  }
  EXPECT_LT(Quantile(on_neighbour, 0.95), 0.003);
  EXPECT_EQ(on_target, 0);
  for (int64_t i = 0; i < target->points_B.rows(); ++i) {
    const Vec3 p_B = target->points_B.row(i).transpose().cast<double>();
    ASSERT_GT(std::abs(BoxDistance(X_NB * p_B, neighbour_size / 2)), 0.003);
  }
}

// The robot's own points are gone from every view: each view's robot
// pixels (the simulator's labels, for the test only) are masked, and no
// fused point lies on a link, although the hand and the fingers are in
// the volume and in both pictures.
TEST(TsdfFusionTest, RobotPointsGoneFromEveryView) {
  const auto model = Model(MakeBoxMesh(Vec3(0.06, 0.10, 0.08)));
  const Views v = Render(model);
  TsdfOptions o;
  o.voxel_size_m = 0.006;
  o.truncation_m = 0.024;
  // Everything from the table to above the hand at the viewpoint.
  const Vec3 hand_B = v.wrist.X_BC.translation();
  const Vec3 object_B = v.X_WB.inverse() * v.X_WO.translation();
  o.box_B.min = object_B.cwiseMin(hand_B) - Vec3(0.25, 0.25, 0.1);
  o.box_B.max = object_B.cwiseMax(hand_B) + Vec3(0.25, 0.25, 0.2);
  auto volume = TsdfVolume::Create(o);
  ASSERT_TRUE(volume.ok());
  const std::pair<const DepthFrame*, const sim::DepthCapture*> views[] = {
      {&v.external, &v.external_capture}, {&v.wrist, &v.wrist_capture}};
  for (const auto& [frame, capture] : views) {
    auto mask = RobotPixelMask(*frame, Links());
    ASSERT_TRUE(mask.ok()) << mask.status();
    int64_t robot = 0, left = 0;
    for (size_t p = 0; p < mask->size(); ++p) {
      const int s = capture->image.segment[p];
      if (s < 0 || capture->labels[size_t(s)].kind != sim::SegmentLabel::kRobot) continue;
      ++robot;
      left += (*mask)[p] == 0 ? 1 : 0;
    }
    std::printf("view: %lld robot pixels, %lld not masked\n", (long long)robot, (long long)left);
    // The arm is in the external picture; the wrist camera sits beside the
    // hand, its fingers outside its field of view, so only its mask is checked.
    if (frame == &v.external) {
      EXPECT_GT(robot, 500);
    }
    EXPECT_EQ(left, 0);
    ASSERT_TRUE(volume->Integrate(*frame, *mask).ok());
  }
  auto surface = volume->ExtractSurface();
  ASSERT_TRUE(surface.ok());
  // No fused point within 1 cm of a link at either view's joint state.
  for (const DepthFrame* frame : {&v.external, &v.wrist}) {
    RobotFilterOptions near;
    near.margin_m = 0.01;
    auto on_robot =
        RemoveRobot(surface->points_B, frame->q, frame->finger_opening_m, Links(), near);
    ASSERT_TRUE(on_robot.ok());
    EXPECT_EQ(on_robot->num_removed(), 0);
  }
  // Without the masks the same views put the robot into the volume (the
  // check above can fail).
  auto unmasked = TsdfVolume::Create(o);
  ASSERT_TRUE(unmasked.ok());
  ASSERT_TRUE(unmasked->Integrate(v.external).ok());
  ASSERT_TRUE(unmasked->Integrate(v.wrist).ok());
  auto with_robot = unmasked->ExtractSurface();
  ASSERT_TRUE(with_robot.ok());
  RobotFilterOptions near;
  near.margin_m = 0.01;
  auto on_robot =
      RemoveRobot(with_robot->points_B, v.wrist.q, v.wrist.finger_opening_m, Links(), near);
  ASSERT_TRUE(on_robot.ok());
  EXPECT_GT(on_robot->num_removed(), 100);
}

// Bad input gives a clear error and changes nothing.
TEST(TsdfFusionTest, BadInputIsRefusedAndChangesNothing) {
  TsdfOptions o;
  o.box_B.min = Vec3(0.3, -0.2, -0.1);
  o.box_B.max = Vec3(0.7, 0.2, 0.2);
  auto volume = TsdfVolume::Create(o);
  ASSERT_TRUE(volume.ok());
  EXPECT_EQ(volume->ExtractSurface().status().code(), absl::StatusCode::kFailedPrecondition);

  DepthFrame good;
  good.intrinsics.width = 8;
  good.intrinsics.height = 6;
  good.intrinsics.fx = good.intrinsics.fy = 10;
  good.intrinsics.cx = 4;
  good.intrinsics.cy = 3;
  good.depth_m.assign(48, 0.5f);
  good.X_BC.translation() = Vec3(0.5, 0, 0.6);
  good.X_BC.linear() = Eigen::AngleAxisd(M_PI, Vec3::UnitX()).toRotationMatrix();

  DepthFrame nan_depth = good;
  nan_depth.depth_m[7] = std::numeric_limits<float>::quiet_NaN();
  DepthFrame zero_intrinsics = good;
  zero_intrinsics.intrinsics.fx = 0;
  DepthFrame skewed = good;
  skewed.X_BC.linear() *= 1.1;  // not orthonormal
  for (const DepthFrame* bad : {&nan_depth, &zero_intrinsics, &skewed}) {
    const auto r = volume->Integrate(*bad);
    EXPECT_EQ(r.status().code(), absl::StatusCode::kInvalidArgument) << r.status();
  }
  EXPECT_EQ(volume->Integrate(good, std::vector<uint8_t>(47, 0)).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(volume->num_views(), 0);
  EXPECT_EQ(volume->ExtractSurface().status().code(), absl::StatusCode::kFailedPrecondition);
  EXPECT_FALSE(volume->Observed(Vec3(0.5, 0, 0.1)));

  // The good frame then integrates (a plane at z = 0.1 in B, seen from above).
  ASSERT_TRUE(volume->Integrate(good).ok());
  EXPECT_TRUE(volume->Observed(Vec3(0.5, 0, 0.1)));
  auto surface = volume->ExtractSurface();
  ASSERT_TRUE(surface.ok());
  ASSERT_GT(surface->points_B.rows(), 0);
  EXPECT_NEAR(surface->points_B.col(2).cast<double>().mean(), 0.1, 1e-3);
  EXPECT_GT(surface->normals_B.col(2).minCoeff(), 0.99f);  // up, toward the camera

  TsdfOptions bad = o;
  bad.voxel_size_m = 0;
  EXPECT_EQ(TsdfVolume::Create(bad).status().code(), absl::StatusCode::kInvalidArgument);
  bad = o;
  bad.truncation_m = 0.001;  // under one voxel
  EXPECT_EQ(TsdfVolume::Create(bad).status().code(), absl::StatusCode::kInvalidArgument);
  bad = o;
  bad.box_B.max.x() = bad.box_B.min.x();
  EXPECT_EQ(TsdfVolume::Create(bad).status().code(), absl::StatusCode::kInvalidArgument);
  bad = o;
  bad.voxel_size_m = 0.0005;
  bad.truncation_m = 0.002;
  EXPECT_EQ(TsdfVolume::Create(bad).status().code(), absl::StatusCode::kResourceExhausted);
}

}  // namespace
}  // namespace scn::perception
