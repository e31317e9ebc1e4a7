#include "planner/pictures.h"

#include <algorithm>
#include <cmath>

#include "core/robot/kinematics.h"

namespace scn::planner {
namespace {

void Dot(RgbImage* im, int x, int y, int r, const std::array<uint8_t, 3>& c) {
  for (int dy = -r + 1; dy < r; ++dy)
    for (int dx = -r + 1; dx < r; ++dx) im->Set(x + dx, y + dy, c[0], c[1], c[2]);
}

void Line(RgbImage* im, Eigen::Vector2d a, Eigen::Vector2d b, int r,
          const std::array<uint8_t, 3>& c) {
  const double len = (b - a).norm();
  const int steps = std::max(1, static_cast<int>(std::ceil(len)));
  if (steps > 4000) return;  // a point near the camera plane: skip the segment
  for (int k = 0; k <= steps; ++k) {
    const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / steps);
    Dot(im, static_cast<int>(std::lround(p.x())), static_cast<int>(std::lround(p.y())), r, c);
  }
}

}  // namespace

RgbImage DrawLayers(const RgbImage& background, const CameraIntrinsics& k, const Pose& X_BC,
                    const std::vector<PictureLayer>& layers) {
  RgbImage im = background;
  if (im.width != k.width || im.height < k.height) return im;
  const Pose X_CB = X_BC.inverse();
  for (const PictureLayer& layer : layers) {
    bool have_prev = false;
    Eigen::Vector2d prev;
    for (const Vec3& p_B : layer.points_B) {
      const Vec3 p_C = X_CB * p_B;
      if (!(p_C.z() > 0.05) || !p_C.allFinite()) {
        have_prev = false;
        continue;
      }
      const Eigen::Vector2d uv(k.fx * p_C.x() / p_C.z() + k.cx, k.fy * p_C.y() / p_C.z() + k.cy);
      if (layer.polyline && have_prev) {
        Line(&im, prev, uv, layer.radius, layer.color);
      } else {
        Dot(&im, static_cast<int>(std::lround(uv.x())), static_cast<int>(std::lround(uv.y())),
            layer.radius, layer.color);
      }
      prev = uv;
      have_prev = true;
    }
  }
  return im;
}

std::vector<PictureLayer> MppiLayers(const planning::MppiPlanner& mppi,
                                     const planning::MppiResult& result,
                                     const panda::JointVector& q0) {
  std::vector<PictureLayer> layers;
  const int T = mppi.options().rollouts, H = mppi.options().horizon;
  const std::vector<double>& w = mppi.rollouts();
  const size_t stride = static_cast<size_t>(H + 1) * panda::kNumJoints;
  for (int i = 0; i < T && (i + 1) * stride <= w.size(); ++i) {
    PictureLayer l;
    l.color = {150, 150, 150};
    l.polyline = true;
    const int free = i < static_cast<int>(result.collision_free_steps.size())
                         ? result.collision_free_steps[i]
                         : H;
    for (int s = 0; s <= std::min(free, H); ++s) {
      panda::JointVector q;
      for (int j = 0; j < panda::kNumJoints; ++j) q[j] = w[i * stride + s * panda::kNumJoints + j];
      l.points_B.push_back(panda::TcpPose(q).translation());
    }
    layers.push_back(std::move(l));
  }
  PictureLayer plan;
  plan.color = {220, 30, 30};
  plan.radius = 2;
  plan.polyline = true;
  plan.points_B.push_back(panda::TcpPose(q0).translation());
  for (const auto& q : result.trajectory) plan.points_B.push_back(panda::TcpPose(q).translation());
  layers.push_back(std::move(plan));
  return layers;
}

std::vector<PictureLayer> GraspLayers(const PointCloud& gripper_H,
                                      const std::vector<planning::GraspPlan>& plans,
                                      int highlight) {
  std::vector<PictureLayer> layers;
  for (size_t g = 0; g < plans.size(); ++g) {
    const bool bold = static_cast<int>(g) < highlight;
    PictureLayer l;
    l.color = bold ? std::array<uint8_t, 3>{20, 200, 60} : std::array<uint8_t, 3>{120, 200, 140};
    l.radius = bold ? 2 : 1;
    for (Eigen::Index i = 0; i < gripper_H.rows(); i += bold ? 1 : 4)
      l.points_B.push_back(plans[g].grasp.X_BH * gripper_H.row(i).cast<double>().transpose());
    layers.push_back(std::move(l));
    PictureLayer goal;
    goal.color = {240, 200, 0};
    goal.radius = 3;
    goal.points_B.push_back(panda::TcpPose(plans[g].q_pregrasp).translation());
    layers.push_back(std::move(goal));
  }
  return layers;
}

}  // namespace scn::planner
