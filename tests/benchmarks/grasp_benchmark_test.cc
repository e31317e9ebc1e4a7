#include "core/benchmarks/grasp_benchmark.h"

#include <gtest/gtest.h>

#include <cmath>
#include <mutex>
#include <vector>

#include "core/geometry/pose.h"

namespace scn::benchmarks {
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

// Test-only checker that remembers the poses it was asked about.
class Recorder final : public CollisionChecker {
 public:
  CheckerCapabilities capabilities() const override { return never_.capabilities(); }
  std::vector<Pose> poses() const {
    std::lock_guard<std::mutex> lock(mu_);
    return poses_;
  }

 protected:
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> DoEncodeScene(const float* cloud,
                                                                     int64_t n) const override {
    return never_.EncodeScene(cloud, n);
  }
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> DoEncodeObject(const float* cloud,
                                                                       int64_t n) const override {
    return never_.EncodeObject(cloud, n);
  }
  absl::Status DoScorePoses(const SceneEncoding& scene, const ObjectEncoding& object,
                            const float* poses, int64_t n, float* p, uint8_t* oov) const override {
    {
      std::lock_guard<std::mutex> lock(mu_);
      for (int64_t i = 0; i < n; ++i) poses_.push_back(PoseFromRow12(poses + 12 * i));
    }
    return never_.ScorePoses(scene, object, poses, n, p, oov);
  }

 private:
  NeverCollides never_;
  mutable std::mutex mu_;
  mutable std::vector<Pose> poses_;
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

// table_as_plane (the planner's way): a checker that calls everything free
// now predicts exactly the poses whose gripper cloud dips below the table
// top, and each of those truly touches the table (the cloud lies on the
// gripper's surface), so none is a false positive.
TEST(GraspBenchmarkTest, TableAsPlaneFlagsOnlyTrueTableContacts) {
  const NeverCollides never;
  GraspBenchmarkOptions o = SmallRun();
  o.table_as_plane = true;
  o.min_contact_height = -1;  // keep grasps at the table so some dip below it
  o.scenes = 2;
  auto r = RunGraspBenchmark(o, {{"never", &never}});
  ASSERT_TRUE(r.ok()) << r.status();
  const Confusion all = r->checkers[0].all();
  EXPECT_EQ(all.fp, 0);
  EXPECT_GT(all.tp, 0) << "no pose dipped below the table: the test shows nothing";
  EXPECT_LE(all.tp, r->grasp_table_collisions + r->pregrasp_table_collisions);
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

TEST(GraspBenchmarkTest, ApproachesFromBelowAreDroppedByDefault) {
  GraspBenchmarkOptions o = SmallRun();
  o.categories = {ShapeCategory::kMug};
  o.min_contact_height = -1;  // compare the approach filter alone
  EXPECT_EQ(GraspBenchmarkOptions().max_approach_angle_deg, 90.0);
  const Recorder below;
  auto kept = RunGraspBenchmark(o, {{"recorder", &below}});
  ASSERT_TRUE(kept.ok()) << kept.status();
  EXPECT_GT(kept->dropped_approach, 0);
  const std::vector<Pose> poses = below.poses();
  ASSERT_EQ(static_cast<int64_t>(poses.size()), 2 * kept->grasps);
  for (size_t i = 0; i < poses.size(); ++i) {
    // Approach (hand z) never points above the horizontal; the pre-grasp
    // (odd rows) sits 5 cm back along it.
    EXPECT_LE(poses[i].linear()(2, 2), 1e-12);
    if (i % 2 == 1) {
      EXPECT_TRUE(poses[i].isApprox(planning::PreGraspPose(poses[i - 1], o.pregrasp_offset), 1e-6));
    }
  }
  o.max_approach_angle_deg = 180;
  const Recorder all;
  auto every = RunGraspBenchmark(o, {{"recorder", &all}});
  ASSERT_TRUE(every.ok()) << every.status();
  EXPECT_EQ(every->dropped_approach, 0);
  EXPECT_EQ(every->grasps, kept->grasps + kept->dropped_approach);
  int64_t from_below = 0;
  for (const Pose& X : all.poses()) from_below += X.linear()(2, 2) > 0.0 ? 1 : 0;
  EXPECT_GT(from_below, 0);
}

TEST(GraspBenchmarkTest, ContactsOnTheTableAreDropped) {
  // Boxes rest on a face: pairs across the box's height have a contact there.
  const NeverCollides never;
  GraspBenchmarkOptions o = SmallRun();
  auto filtered = RunGraspBenchmark(o, {{"never", &never}});
  o.min_contact_height = -1;
  auto unfiltered = RunGraspBenchmark(o, {{"never", &never}});
  ASSERT_TRUE(filtered.ok() && unfiltered.ok());
  EXPECT_GT(filtered->dropped_contact, 0);
  EXPECT_EQ(unfiltered->dropped_contact, 0);
  EXPECT_EQ(unfiltered->grasps, filtered->grasps + filtered->dropped_contact);
  ASSERT_EQ(filtered->categories.size(), 1u);
  EXPECT_EQ(filtered->categories[0].grasps, filtered->grasps);
  EXPECT_EQ(filtered->categories[0].dropped_contact, filtered->dropped_contact);
  EXPECT_EQ(filtered->categories[0].grasp_collisions, filtered->grasp_collisions);
  EXPECT_EQ(filtered->categories[0].pregrasp_table_collisions, filtered->pregrasp_table_collisions);
  EXPECT_LE(filtered->grasp_table_collisions, filtered->grasp_collisions);
  EXPECT_LE(filtered->pregrasp_table_collisions, filtered->pregrasp_collisions);
  // Grasps free of their object collide only now and then (table, neighbours).
  EXPECT_LT(filtered->grasp_collisions, filtered->grasps / 2);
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
}  // namespace scn::benchmarks
