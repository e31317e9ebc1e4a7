// Depth capture with the robot in view, and the ground-truth picture.
#include <algorithm>
#include <cmath>

#include "core/geometry/pose.h"
#include "core/sim/workcell.h"
#include "core/world/renderer.h"

namespace scn::sim {
namespace {

// The renderer's scene is frozen after its first render, and the robot
// moves, so every capture builds one: objects, table, links, held object.
struct Built {
  std::unique_ptr<DepthRenderer> renderer;
  std::vector<SegmentLabel> labels;
};

void DrawLine(RgbImage* img, double u0, double v0, double u1, double v1, uint8_t r, uint8_t g,
              uint8_t b) {
  const int n = static_cast<int>(std::ceil(std::max(std::abs(u1 - u0), std::abs(v1 - v0)))) + 1;
  for (int i = 0; i <= n && n < 100000; ++i) {
    const double t = double(i) / n;
    const int x = static_cast<int>(std::lround(u0 + t * (u1 - u0)));
    const int y = static_cast<int>(std::lround(v0 + t * (v1 - v0)));
    for (int d = 0; d < 2; ++d) img->Set(x + d, y, r, g, b);
  }
}

}  // namespace

DepthCapture Workcell::CaptureDepth(bool noise, uint64_t noise_seed) const {
  return CaptureFrom(options_.camera, noise, noise_seed);
}

Pose Workcell::X_HC() {
  // Camera axes = hand axes (z along the approach), clear of the hand body
  // so the fingers and the scene below are in view.
  Pose X = Pose::Identity();
  X.translation() = Vec3(0.07, 0.0, 0.05);
  return X;
}

CameraIntrinsics Workcell::WristIntrinsics() {
  CameraIntrinsics k;  // a D435-like depth stream at 424 x 240
  k.width = 424;
  k.height = 240;
  k.fx = k.fy = 212.0;
  k.cx = 211.5;
  k.cy = 119.5;
  return k;
}

Camera Workcell::WristCamera() const {
  Camera camera;
  camera.intrinsics = WristIntrinsics();
  camera.X_WC = LinkPoses()[static_cast<int>(panda::Link::kHand)] * X_HC();
  return camera;
}

DepthCapture Workcell::CaptureWristDepth(bool noise, uint64_t noise_seed) const {
  return CaptureFrom(WristCamera(), noise, noise_seed);
}

DepthCapture Workcell::CaptureFrom(const Camera& camera, bool noise, uint64_t noise_seed) const {
  const auto t0 = std::chrono::steady_clock::now();
  DepthCapture out;
  DepthRenderer renderer;
  if (table_.present) {
    TriangleMesh table = MakeTableMesh(table_.size_x, table_.size_y, table_.thickness);
    Pose X_WT = Pose::Identity();
    X_WT.translation() = Vec3(table_.center_x, table_.center_y, 0);
    renderer.AddMesh(TransformMesh(X_WT, table));
    out.labels.push_back({SegmentLabel::kTable, -1, ""});
  }
  const auto X_WL = LinkPoses();
  for (int i = 0; i < static_cast<int>(objects_.size()); ++i) {
    if (objects_[i].on_floor) continue;
    const Pose X_WO = i == held_ ? HeldPose_W(X_WL) : objects_[i].X_WO;
    renderer.AddMesh(TransformMesh(X_WO, objects_[i].model->mesh_O));
    out.labels.push_back({SegmentLabel::kObject, i, ""});
  }
  for (int l = 0; l < panda::kNumLinks; ++l) {
    const auto link = static_cast<panda::Link>(l);
    renderer.AddMesh(TransformMesh(X_WL[l], robot_model_.shape(link).mesh_L));
    out.labels.push_back({SegmentLabel::kRobot, -1, panda::LinkName(link)});
  }
  renderer.RenderInto(camera, &out.image, /*threads=*/0);
  if (noise) {
    Rng rng(noise_seed);
    AddDepthNoise(&out.image, options_.depth_noise, rng);
  }
  out.camera = camera;
  out.state = state();
  metrics_.compute_time_s +=
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return out;
}

RgbImage Workcell::DrawPicture(int width, int height) const {
  // An overview camera further back and to the side than the depth camera.
  Camera view =
      MakeCamera(/*azimuth=*/-0.7, /*elevation=*/0.65, /*distance=*/2.6, Vec3(0.2, 0, 0.2));
  view.intrinsics.width = width;
  view.intrinsics.height = height;
  view.intrinsics.fx = view.intrinsics.fy = 0.9 * width;
  view.intrinsics.cx = 0.5 * width;
  view.intrinsics.cy = 0.5 * height;
  const DepthCapture cap = CaptureFrom(view, false, 0);

  RgbImage img(width, height, 245);
  const DepthImage& d = cap.image;
  const Mat3 R = view.X_WC.linear();
  for (int v = 1; v + 1 < height; ++v) {
    for (int u = 1; u + 1 < width; ++u) {
      const int s = d.segment[size_t(v) * width + u];
      if (s < 0) continue;
      // Shading from the depth image's normal (finite differences in C).
      auto point = [&](int uu, int vv) {
        const double z = d.at(uu, vv);
        return Vec3((uu - view.intrinsics.cx) * z / view.intrinsics.fx,
                    (vv - view.intrinsics.cy) * z / view.intrinsics.fy, z);
      };
      Vec3 n = (point(u + 1, v) - point(u - 1, v)).cross(point(u, v + 1) - point(u, v - 1));
      double shade = 0.75;
      if (n.norm() > 0 && d.at(u + 1, v) > 0 && d.at(u, v + 1) > 0 && d.at(u - 1, v) > 0 &&
          d.at(u, v - 1) > 0) {
        n = (R * n.normalized()).eval();
        if (n.dot(view.X_WC.translation() - view.X_WC * point(u, v)) < 0) n = -n;
        shade = 0.45 + 0.55 * std::max(0.0, n.dot(Vec3(0.3, -0.4, 0.85).normalized()));
      }
      const SegmentLabel& label = cap.labels[s];
      double r = 190, g = 190, b = 195;
      if (label.kind == SegmentLabel::kObject) {
        uint8_t cr, cg, cb;
        ColorRamp(0.15 + 0.7 * std::fmod(label.object * 0.37, 1.0), &cr, &cg, &cb);
        r = cr, g = cg, b = cb;
        if (label.object == held_) r = 230, g = 40, b = 40;
      } else if (label.kind == SegmentLabel::kRobot) {
        r = 235, g = 140, b = 40;
      }
      img.Set(u, v, static_cast<uint8_t>(r * shade), static_cast<uint8_t>(g * shade),
              static_cast<uint8_t>(b * shade));
    }
  }
  // The depth camera's frustum, 0.6 m deep.
  const CameraIntrinsics& k = options_.camera.intrinsics;
  const double depth = 0.6;
  PointCloud corners(5, 3);
  const double us[4] = {0, double(k.width), double(k.width), 0};
  const double vs[4] = {0, 0, double(k.height), double(k.height)};
  corners.row(0) = options_.camera.X_WC.translation().cast<float>().transpose();
  for (int c = 0; c < 4; ++c) {
    const Vec3 p_C((us[c] - k.cx) * depth / k.fx, (vs[c] - k.cy) * depth / k.fy, depth);
    corners.row(c + 1) = (options_.camera.X_WC * p_C).cast<float>().transpose();
  }
  const auto uvz = Project(corners, view);
  for (int c = 0; c < 4; ++c) {
    if (uvz(0, 2) <= 0 || uvz(c + 1, 2) <= 0 || uvz((c + 1) % 4 + 1, 2) <= 0) continue;
    DrawLine(&img, uvz(0, 0), uvz(0, 1), uvz(c + 1, 0), uvz(c + 1, 1), 20, 60, 200);
    DrawLine(&img, uvz(c + 1, 0), uvz(c + 1, 1), uvz((c + 1) % 4 + 1, 0), uvz((c + 1) % 4 + 1, 1),
             20, 60, 200);
  }
  return img;
}

}  // namespace scn::sim
