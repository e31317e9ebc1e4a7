#include "core/planning/grasp_benchmark.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/geometry/pose.h"

namespace scn::planning {
namespace {

// Test-only checker: every pose is free (probability 0); poses whose object
// centroid leaves the scene volume are flagged.
class NeverCollides final : public CollisionChecker {
 public:
  CheckerCapabilities capabilities() const override {
    CheckerCapabilities c;
    c.name = "never";
    c.probabilistic = false;
    c.volume_M = Aabb{SceneVolume().lower, SceneVolume().upper};
    return c;
  }

 protected:
  struct Scene final : SceneEncoding {
    size_t bytes() const override { return 0; }
  };
  struct Object final : ObjectEncoding {
    size_t bytes() const override { return 0; }
  };
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float*,
                                                                     int64_t n) const override {
    auto s = std::make_shared<Scene>();
    s->points_in = s->points_kept = n;
    return std::shared_ptr<const SceneEncoding>(s);
  }
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float* cloud,
                                                                       int64_t n) const override {
    auto o = std::make_shared<Object>();
    Vec3 sum = Vec3::Zero();
    for (int64_t i = 0; i < n; ++i) sum += Vec3(cloud[3 * i], cloud[3 * i + 1], cloud[3 * i + 2]);
    o->centroid_O = sum / static_cast<double>(n);
    o->points_in = n;
    return std::shared_ptr<const ObjectEncoding>(o);
  }
  absl::Status DoScorePoses(const SceneEncoding&, const ObjectEncoding& object, const float* poses,
                            int64_t n, float* p, uint8_t* oov) const override {
    const SceneVolume volume;
    for (int64_t i = 0; i < n; ++i) {
      p[i] = 0.0f;
      oov[i] = volume.Contains(PoseFromRow12(poses + 12 * i) * object.centroid_O) ? 0 : 1;
    }
    return absl::OkStatus();
  }
};

GraspBenchmarkOptions SmallRun() {
  GraspBenchmarkOptions o;
  o.scenes = 1;
  o.seed = 5;
  o.categories = {ShapeCategory::kBox};
  o.grasps_per_object = 6;
  o.render.scene_points = 4096;
  o.gripper_points = 256;
  return o;
}

TEST(GraspBenchmarkTest, TrivialCheckerHasZeroRecall) {
  const NeverCollides never;
  auto r = RunGraspBenchmark(SmallRun(), {{"never", &never}});
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_EQ(r->scenes.size(), 1u);
  EXPECT_GE(r->objects, 7);
  EXPECT_LE(r->objects, 10);
  EXPECT_GT(r->grasps, 0);
  EXPECT_EQ(r->included_grasps + r->excluded_grasps, r->grasps);
  EXPECT_EQ(r->included_pregrasps + r->excluded_pregrasps, r->grasps);
  ASSERT_EQ(r->checkers.size(), 1u);
  const CheckerGraspMetrics& m = r->checkers[0];
  EXPECT_EQ(m.name, "never");
  EXPECT_EQ(m.grasp.total(), r->included_grasps);
  EXPECT_EQ(m.pregrasp.total(), r->included_pregrasps);
  EXPECT_EQ(m.flagged_out_of_volume, r->excluded_grasps + r->excluded_pregrasps);
  const Confusion all = m.all();
  ASSERT_GT(all.tp + all.fn, 0) << "the scene should have colliding grasps";
  EXPECT_EQ(all.tp + all.fp, 0);
  EXPECT_EQ(all.recall(), 0.0);
  EXPECT_TRUE(std::isnan(all.precision()));
  EXPECT_NEAR(
      all.accuracy(),
      1.0 - static_cast<double>(r->included_grasp_collisions + r->included_pregrasp_collisions) /
                all.total(),
      1e-12);
  ASSERT_EQ(m.scene_seconds_per_grasp.size(), 1u);
  EXPECT_GT(m.seconds_per_grasp_mean, 0.0);
  EXPECT_GE(r->pregrasp_collisions, 0);

  const std::string md = GraspBenchmarkMarkdown(*r);
  EXPECT_NE(md.find("| never |"), std::string::npos) << md;
  const std::string json = GraspBenchmarkJson(*r);
  EXPECT_NE(json.find("\"never\""), std::string::npos);
  EXPECT_NE(json.find("\"precision\": null"), std::string::npos);
}

TEST(GraspBenchmarkTest, LabelsDoNotDependOnThreads) {
  const NeverCollides never;
  GraspBenchmarkOptions o = SmallRun();
  o.threads = 1;
  auto a = RunGraspBenchmark(o, {{"never", &never}});
  o.threads = 2;
  auto b = RunGraspBenchmark(o, {{"never", &never}});
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->grasps, b->grasps);
  EXPECT_EQ(a->grasp_collisions, b->grasp_collisions);
  EXPECT_EQ(a->pregrasp_collisions, b->pregrasp_collisions);
  EXPECT_EQ(a->excluded_grasps, b->excluded_grasps);
}

TEST(GraspBenchmarkTest, RejectsBadOptions) {
  const NeverCollides never;
  GraspBenchmarkOptions o = SmallRun();
  o.scenes = 0;
  EXPECT_EQ(RunGraspBenchmark(o, {}).status().code(), absl::StatusCode::kInvalidArgument);
  o = SmallRun();
  o.categories = {ShapeCategory::kUser};
  EXPECT_EQ(RunGraspBenchmark(o, {}).status().code(), absl::StatusCode::kInvalidArgument);
  o = SmallRun();
  EXPECT_EQ(RunGraspBenchmark(o, {{"null", nullptr}}).status().code(),
            absl::StatusCode::kInvalidArgument);
  o.pregrasp_offset = -1;
  EXPECT_EQ(RunGraspBenchmark(o, {{"never", &never}}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::planning
