// Test doubles for the planning algorithms: a ConfigurationScorer whose
// collisions are given by functions (joint space or object poses), counting
// its calls, and a synthetic observed object (a box's visible faces with
// outward normals).
#pragma once

#include <functional>
#include <map>
#include <string>
#include <vector>

#include "core/common/random.h"
#include "core/engine/collision_checker.h"
#include "core/planning/configuration_scorer.h"
#include "core/planning/grasp_selection.h"
#include "core/planning/mppi.h"
#include "core/planning/placement.h"

namespace scn::planning::testing {

class FakeScorer : public ConfigurationScorer {
 public:
  // Collision probability of one configuration (7 joints) / one pose X_BO.
  std::function<float(const double* q, const ConfigurationQuery& query)> config_probability =
      [](const double*, const ConfigurationQuery&) { return 0.f; };
  std::function<float(const Pose& X_BO, const ObjectHandle& object)> pose_probability =
      [](const Pose&, const ObjectHandle&) { return 0.f; };

  absl::Status SetScene(const float*, int64_t n) override {
    ++scene_calls;
    scene_points = n;
    scene_sizes.push_back(n);
    return absl::OkStatus();
  }
  absl::StatusOr<ObjectHandle> AddObject(const float*, int64_t n) override {
    ObjectHandle h{"fake-" + std::to_string(objects.size() + 1)};
    objects[h.id] = n;
    return h;
  }
  absl::Status ReleaseObject(const ObjectHandle& object) override {
    if (objects.erase(object.id) == 0) return absl::NotFoundError("fake: unknown object");
    ++released;
    return absl::OkStatus();
  }
  absl::Status ScoreConfigurations(const ConfigurationQuery& query,
                                   RobotResult* result) const override {
    if (query.held.valid() && objects.count(query.held.id) == 0) {
      return absl::NotFoundError("fake: unknown object");
    }
    ++config_calls;
    config_call_scenes.push_back(scene_points);
    configs_scored += query.num_configs;
    last_held = query.held;
    const size_t Q = static_cast<size_t>(query.num_configs);
    result->probabilities.assign(Q, 0.f);
    result->out_of_volume.assign(Q, 0);
    result->self_collision.assign(Q, 0);
    result->within_limits.assign(Q, 1);
    for (size_t i = 0; i < Q; ++i) {
      const double* q = query.joints + 7 * i;
      result->probabilities[i] = config_probability(q, query);
      result->within_limits[i] = panda::WithinLimits(q, 1e-9);
    }
    // With return_links, the configuration's probability is the left
    // finger's (link 8), every other link 0.
    result->num_links = query.return_links ? 10 : 0;
    result->link_probabilities.assign(Q * result->num_links, 0.f);
    for (size_t i = 0; i < Q && query.return_links; ++i) {
      result->link_probabilities[i * 10 + 8] = result->probabilities[i];
    }
    return absl::OkStatus();
  }
  absl::Status ScoreObjectPoses(const ObjectHandle& object, const float* poses_B, int64_t n,
                                float* probabilities, uint8_t* out_of_volume) const override {
    if (objects.count(object.id) == 0) return absl::NotFoundError("fake: unknown object");
    ++pose_calls;
    pose_call_scenes.push_back(scene_points);
    poses_scored += n;
    for (int64_t i = 0; i < n; ++i) {
      probabilities[i] = pose_probability(PoseFromRow12(poses_B + 12 * i), object);
      out_of_volume[i] = 0;
    }
    return absl::OkStatus();
  }
  double threshold() const override { return 0.5; }

  std::map<std::string, int64_t> objects;
  int scene_calls = 0;
  int released = 0;
  int64_t scene_points = 0;
  std::vector<int64_t> scene_sizes;  // of every SetScene, in order
  // The scene's size at every pose and configuration call, in order.
  mutable std::vector<int64_t> pose_call_scenes, config_call_scenes;
  mutable int config_calls = 0, pose_calls = 0;
  mutable int64_t configs_scored = 0, poses_scored = 0;
  mutable ObjectHandle last_held;
};

// The five visible faces (all but the bottom) of an axis-aligned box of
// full size `size` resting on z = table_z at (x, y): n points per face,
// outward normals. Points and normals n x 3 each, row-major.
inline void BoxCloud(double x, double y, double table_z, const Vec3& size, int n, uint64_t seed,
                     std::vector<float>* points, std::vector<float>* normals) {
  Rng rng(seed);
  const Vec3 c(x, y, table_z + size.z() / 2), h = size / 2;
  points->clear();
  normals->clear();
  for (int face = 0; face < 5; ++face) {
    const int axis = face / 2;  // 0: x, 1: y, 2: z (top only)
    const double sign = (face % 2 == 0) ? 1.0 : -1.0;
    for (int i = 0; i < n; ++i) {
      Vec3 p(rng.Uniform(-h.x(), h.x()), rng.Uniform(-h.y(), h.y()), rng.Uniform(-h.z(), h.z()));
      p[axis] = sign * h[axis];
      if (axis == 2) p.z() = h.z();  // the top face
      Vec3 nrm = Vec3::Zero();
      nrm[axis] = axis == 2 ? 1.0 : sign;
      const Vec3 q = c + p;
      for (int k = 0; k < 3; ++k) {
        points->push_back(static_cast<float>(q[k]));
        normals->push_back(static_cast<float>(nrm[k]));
      }
    }
  }
}

// Module options with every threshold at `t` (FakeScorer's 0.5 by default),
// as ResolveThresholds would set them without overrides.
inline MppiOptions MppiAt(double t = 0.5) {
  MppiOptions o;
  o.collision_threshold = t;
  return o;
}
inline GraspSelectionOptions GraspAt(double t = 0.5) {
  GraspSelectionOptions o;
  o.gripper_threshold = o.configuration_threshold = t;
  return o;
}
inline PlacementOptions PlacementAt(double t = 0.5) {
  PlacementOptions o;
  o.object_pose_threshold = o.configuration_threshold = t;
  return o;
}

}  // namespace scn::planning::testing
