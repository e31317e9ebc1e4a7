// The far side by a half turn about the vertical: on frames the simulated
// workcell's external camera renders, the turned surface of a turned box,
// a lying cylinder and a bottle lies on the true surface with the true
// normals, where the hull completion's walls are vertical; bad input is
// refused.
#include "core/perception/mirror_completion.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>
#include <vector>

#include "core/common/status.h"
#include "core/geometry/pose.h"
#include "core/perception/normals.h"
#include "core/perception/shape_completion.h"
#include "core/sim/capture_frame.h"
#include "core/sim/workcell.h"
#include "core/world/shapes.h"

namespace scn::perception {
namespace {

struct View {
  DepthFrame frame;
  PointCloud points_B, normals_B;  // the object's points, normals toward the camera
  Plane table_B;
  Pose X_OB;  // the object frame from B
};

// One object, turned by yaw_rad about the vertical from facing the camera
// with its x axis, at the reachable region's centre with the arm at its start (out of the object's
// pixels); the object's points are the deprojected ones inside its box grown by 1 cm and 3 mm above
// the table (the test's ground truth stands in for perception's clusters).
View Render(TriangleMesh mesh, double yaw_rad) {
  auto model = MakeObjectFromMesh(std::move(mesh), "test-object", "");
  SCN_CHECK(model.ok());
  auto wc = sim::Workcell::Create({});
  SCN_CHECK(wc.ok());
  (*wc)->ClearScene();
  Pose X_WO = Pose::Identity();
  X_WO.translation() = Vec3(0.1, 0.05, -(*model)->bounds_O.min.z());
  const Vec3 to_camera_W = (*wc)->camera().X_WC.translation() - X_WO.translation();
  const double facing = std::atan2(to_camera_W.y(), to_camera_W.x());
  X_WO.linear() = Eigen::AngleAxisd(facing + yaw_rad, Vec3::UnitZ()).toRotationMatrix();
  (*wc)->AddObject(*model, X_WO);
  SCN_CHECK((*wc)->SetJointPositions(sim::Workcell::StartConfiguration()).ok());
  View v;
  const Pose X_WB = (*wc)->X_WB();
  v.frame = sim::ToPerceptionFrame((*wc)->CaptureDepth(), X_WB);
  v.X_OB = X_WO.inverse() * X_WB;
  v.table_B.normal_B = X_WB.inverse().linear() * Vec3::UnitZ();
  v.table_B.offset_m = Vec3::UnitZ().dot(X_WB.translation());
  const Pose X_BC = v.frame.X_BC;
  const CameraIntrinsics& k = v.frame.intrinsics;
  std::vector<Vec3> points;
  for (int r = 0; r < k.height; ++r) {
    for (int c = 0; c < k.width; ++c) {
      const double z = v.frame.depth_m[static_cast<size_t>(r) * k.width + c];
      if (!(z > 0)) continue;
      const Vec3 p_B = X_BC * Vec3((c - k.cx) * z / k.fx, (r - k.cy) * z / k.fy, z);
      const Vec3 p_O = v.X_OB * p_B;
      const Aabb& b = (*model)->bounds_O;
      if ((p_O.array() < b.min.array() - 0.01).any() || (p_O.array() > b.max.array() + 0.01).any())
        continue;
      if (v.table_B.SignedDistance(p_B) < 0.003) continue;
      points.push_back(p_B);
    }
  }
  v.points_B.resize(static_cast<Eigen::Index>(points.size()), 3);
  for (size_t i = 0; i < points.size(); ++i)
    v.points_B.row(i) = points[i].cast<float>().transpose();
  auto normals = EstimateNormals(v.points_B, X_BC.translation());
  SCN_CHECK(normals.ok());
  v.normals_B = normals->normals_B;
  return v;
}

double Quantile(std::vector<double> v, double q) {
  std::sort(v.begin(), v.end());
  return v.empty() ? NAN : v[static_cast<size_t>(q * static_cast<double>(v.size() - 1))];
}

// |distance| to a box of half sizes h about O's origin, and its outward
// normal at the nearest face.
double BoxDistance(const Vec3& p, const Vec3& h, Vec3* normal) {
  const Vec3 q = p.cwiseAbs() - h;
  int a = 0;
  q.maxCoeff(&a);
  *normal = Vec3::Zero();
  (*normal)[a] = p[a] >= 0 ? 1 : -1;
  return std::abs(q.cwiseMax(0.0).norm() + std::min(q.maxCoeff(), 0.0));
}

TEST(MirrorCompletionTest, ATurnedBoxGetsItsHiddenFacesWithTheirNormals) {
  const Vec3 size(0.05, 0.09, 0.07);
  const View v = Render(MakeBoxMesh(size), 0.5);
  ASSERT_GT(v.points_B.rows(), 500);
  auto mirrored = TurnAboutVertical(v.points_B, v.normals_B, v.table_B, v.frame);
  ASSERT_TRUE(mirrored.ok()) << mirrored.status();
  ASSERT_TRUE(mirrored->found);
  ASSERT_GT(mirrored->points_B.rows(), 300);
  // The vertical through the centre is the box's, to a few millimetres.
  const Vec3 centre_O = v.X_OB * mirrored->centre_B;
  EXPECT_LT(centre_O.head<2>().norm(), 0.006) << centre_O.transpose();
  std::vector<double> distance, angle;
  for (Eigen::Index i = 0; i < mirrored->points_B.rows(); ++i) {
    const Vec3 p_O = v.X_OB * mirrored->points_B.row(i).cast<double>().transpose();
    const Vec3 n_O = v.X_OB.linear() * mirrored->normals_B.row(i).cast<double>().transpose();
    Vec3 face;
    distance.push_back(BoxDistance(p_O, 0.5 * size, &face));
    const Vec3 inner = (0.5 * size).array() - p_O.cwiseAbs().array();
    if ((inner.array() < 0.008).count() < 2)  // off the edges
      angle.push_back(std::acos(std::clamp(face.dot(n_O.normalized()), -1.0, 1.0)) * 180 / M_PI);
  }
  std::printf(
      "box: %lld reflected points, |distance| 95%% %.1f mm, normal 95%% %.1f deg, shift %.1f mm\n",
      (long long)mirrored->points_B.rows(), 1e3 * Quantile(distance, 0.95), Quantile(angle, 0.95),
      1e3 * mirrored->shift_m);
  EXPECT_LT(Quantile(distance, 0.95), 0.005);
  EXPECT_LT(Quantile(angle, 0.95), 15);
}

// A cylinder lying across the view: the hull completion stands its far
// side up as a vertical wall (normals horizontal); the half turn puts the
// far upper side, which faces away from the camera, on the true radius
// with the curve's normals, and the hull fills the far lower side, which
// no seen point turns onto.
TEST(MirrorCompletionTest, ALyingCylinderGetsItsCurvedFarSide) {
  const double radius = 0.03, length = 0.12;
  Pose X_lie = Pose::Identity();
  X_lie.linear() = Eigen::AngleAxisd(M_PI / 2, Vec3::UnitY()).toRotationMatrix();
  const TriangleMesh mesh = TransformMesh(
      X_lie,
      RevolveProfile(
          {{0, -length / 2}, {radius, -length / 2}, {radius, length / 2}, {0, length / 2}}, 64));
  const View v = Render(mesh, M_PI / 2 + 0.2);  // the axis nearly across the view
  ASSERT_GT(v.points_B.rows(), 500);
  auto turned = TurnAboutVertical(v.points_B, v.normals_B, v.table_B, v.frame);
  ASSERT_TRUE(turned.ok()) << turned.status();
  ASSERT_TRUE(turned->found);
  auto hull = CompleteOnTable(v.points_B, v.table_B);
  ASSERT_TRUE(hull.ok());
  auto both = CompleteByHalfTurn(v.points_B, v.normals_B, v.table_B, v.frame);
  ASSERT_TRUE(both.ok()) << both.status();
  ASSERT_TRUE(both->found);
  EXPECT_EQ(both->turned, turned->points_B.rows());
  Vec3 toward_camera_O = v.X_OB * v.frame.X_BC.translation();
  toward_camera_O.z() = 0;
  toward_camera_O.normalize();
  // The wall's points on the far side between heights z_lo and z_hi about
  // the axis (O's x): radial error and normal error.
  auto far_band = [&](const PointCloud& points, const PointCloud& normals, Eigen::Index from,
                      double z_lo, double z_hi, std::vector<double>* radial,
                      std::vector<double>* angle) {
    for (Eigen::Index i = from; i < points.rows(); ++i) {
      const Vec3 p_O = v.X_OB * points.row(i).cast<double>().transpose();
      const Vec3 n_O = v.X_OB.linear() * normals.row(i).cast<double>().transpose();
      const Vec3 r(0, p_O.y(), p_O.z());
      if (std::abs(p_O.x()) > length / 2 - 0.01 || r.norm() < 0.5 * radius) continue;
      if (r.dot(toward_camera_O) > 0 || p_O.z() < z_lo || p_O.z() > z_hi) continue;
      radial->push_back(std::abs(r.norm() - radius));
      angle->push_back(std::acos(std::clamp(r.normalized().dot(n_O.normalized()), -1.0, 1.0)) *
                       180 / M_PI);
    }
  };
  std::vector<double> radial, angle, hull_radial, hull_angle, low_radial, low_angle;
  far_band(turned->points_B, turned->normals_B, 0, 0.3 * radius, 0.7 * radius, &radial, &angle);
  far_band(hull->points_B, hull->normals_B, 0, 0.3 * radius, 0.7 * radius, &hull_radial,
           &hull_angle);
  far_band(both->points_B, both->normals_B, both->turned, -radius, -0.5 * radius, &low_radial,
           &low_angle);
  std::printf(
      "lying cylinder, far upper band: turned %zu points, radial 95%% %.1f mm, normal median "
      "%.1f deg; hull %zu points, radial 95%% %.1f mm, normal median %.1f deg; far lower "
      "quarter filled by the hull: %zu points\n",
      radial.size(), 1e3 * Quantile(radial, 0.95), Quantile(angle, 0.5), hull_radial.size(),
      1e3 * Quantile(hull_radial, 0.95), Quantile(hull_angle, 0.5), low_radial.size());
  ASSERT_GT(radial.size(), 50u);
  EXPECT_LT(Quantile(radial, 0.95), 0.005);
  EXPECT_LT(Quantile(angle, 0.5), 12);
  EXPECT_GT(Quantile(hull_angle, 0.5), 2 * Quantile(angle, 0.5));
  EXPECT_GT(low_radial.size(), 20u);

  // Without the walls' fill only the bottom is added under the turned points.
  MirrorCompletionOptions bottom_only;
  bottom_only.fill_walls = false;
  auto under = CompleteByHalfTurn(v.points_B, v.normals_B, v.table_B, v.frame, bottom_only);
  ASSERT_TRUE(under.ok()) << under.status();
  ASSERT_GT(under->points_B.rows(), under->turned);
  for (Eigen::Index i = under->turned; i < under->points_B.rows(); ++i) {
    const Vec3 p = under->points_B.row(i).cast<double>().transpose();
    EXPECT_NEAR(v.table_B.SignedDistance(p), 0, 1e-4);
  }
}

// A bottle stands on the table: the half turn about the vertical keeps
// each height's radius (a reflection through a point would put the neck's
// radius at the foot), so the far side of the body and of the neck lie on
// their radii.
TEST(MirrorCompletionTest, ABottleKeepsItsRadiusAtEveryHeight) {
  const double body = 0.035, neck = 0.012;
  const View v = Render(
      RevolveProfile({{0, 0}, {body, 0}, {body, 0.10}, {neck, 0.13}, {neck, 0.17}, {0, 0.17}}, 64),
      0);
  auto mirrored = TurnAboutVertical(v.points_B, v.normals_B, v.table_B, v.frame);
  ASSERT_TRUE(mirrored.ok()) << mirrored.status();
  ASSERT_TRUE(mirrored->found);
  Vec3 toward_camera_O = v.X_OB * v.frame.X_BC.translation();
  toward_camera_O.z() = 0;
  toward_camera_O.normalize();
  // O is at the centre of mass: the foot lies at bounds_O's min z.
  double foot = 0;
  for (Eigen::Index i = 0; i < v.points_B.rows(); ++i)
    foot = std::min(foot, (v.X_OB * v.points_B.row(i).cast<double>().transpose()).z());
  std::vector<double> body_error, neck_error;
  for (Eigen::Index i = 0; i < mirrored->points_B.rows(); ++i) {
    const Vec3 p_O = v.X_OB * mirrored->points_B.row(i).cast<double>().transpose();
    const Vec3 r(p_O.x(), p_O.y(), 0);
    if (r.dot(toward_camera_O) > -0.5 * r.norm()) continue;  // the far side only
    const double h = p_O.z() - foot;
    if (h > 0.01 && h < 0.09) body_error.push_back(std::abs(r.norm() - body));
    if (h > 0.14 && h < 0.165) neck_error.push_back(std::abs(r.norm() - neck));
  }
  std::printf(
      "bottle far side: body %zu points, radial median %.1f mm, 95%% %.1f mm; neck %zu, median "
      "%.1f mm, 95%% %.1f mm; axis %.1f mm past the middle of the seen extent\n",
      body_error.size(), 1e3 * Quantile(body_error, 0.5), 1e3 * Quantile(body_error, 0.95),
      neck_error.size(), 1e3 * Quantile(neck_error, 0.5), 1e3 * Quantile(neck_error, 0.95),
      1e3 * mirrored->shift_m);
  ASSERT_GT(body_error.size(), 100u);
  ASSERT_GT(neck_error.size(), 10u);
  // The axis errs away from the camera (the farthest the image allows) by
  // a few millimetres; a point reflection would put the neck's radius at
  // the foot, 23 mm inside the body.
  EXPECT_LT(Quantile(body_error, 0.95), 0.008);
  EXPECT_LT(Quantile(neck_error, 0.95), 0.008);
}

TEST(MirrorCompletionTest, BadInputIsRefusedAndTooFewPointsFindNothing) {
  const View v = Render(MakeBoxMesh(Vec3(0.05, 0.05, 0.05)), 0);
  PointCloud nan_points = v.points_B;
  nan_points(0, 1) = NAN;
  EXPECT_FALSE(TurnAboutVertical(nan_points, v.normals_B, v.table_B, v.frame).ok());
  EXPECT_FALSE(TurnAboutVertical(v.points_B, v.normals_B.topRows(3), v.table_B, v.frame).ok());
  Plane tilted = v.table_B;
  tilted.normal_B *= 2;
  EXPECT_FALSE(TurnAboutVertical(v.points_B, v.normals_B, tilted, v.frame).ok());
  MirrorCompletionOptions bad;
  bad.step_m = 0;
  EXPECT_FALSE(TurnAboutVertical(v.points_B, v.normals_B, v.table_B, v.frame, bad).ok());
  DepthFrame no_image = v.frame;
  no_image.depth_m.clear();
  EXPECT_FALSE(TurnAboutVertical(v.points_B, v.normals_B, v.table_B, no_image).ok());
  auto two = TurnAboutVertical(v.points_B.topRows(2), v.normals_B.topRows(2), v.table_B, v.frame);
  ASSERT_TRUE(two.ok());
  EXPECT_FALSE(two->found);
  EXPECT_EQ(two->points_B.rows(), 0);
}

}  // namespace
}  // namespace scn::perception
