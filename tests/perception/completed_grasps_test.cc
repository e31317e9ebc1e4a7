// Perception feeding grasp sampling: on a rendered one-view frame an
// antipodal pair needs the far face, which only shape completion supplies.
// Objects narrow enough for the gripper get candidates once their clouds
// are completed, with one contact always on a measured point.
#include <gtest/gtest.h>

#include <vector>

#include "core/perception/normals.h"
#include "core/perception/perceive.h"
#include "core/perception/shape_completion.h"
#include "core/planning/cloud_grasps.h"
#include "core/planning/gripper.h"
#include "tests/perception/test_frames.h"

namespace scn::perception {
namespace {

TEST(CompletedGraspsTest, GraspableObjectsGetCandidatesOnlyAfterCompletion) {
  const TabletopFrame& f = testing::CleanFrame();
  PerceptionOptions options;
  options.select_target = false;
  auto r = Perceive(f.frame, testing::BuiltInLinks(), options);
  ASSERT_TRUE(r.ok()) << r.status();
  ASSERT_GE(r->clusters.size(), 3u);
  auto hand = planning::Gripper::Create(panda::LinkCollisionModel::BuiltIn(), panda::kMaxOpening);
  ASSERT_TRUE(hand.ok());
  const PointCloud gripper = planning::SampleGripperCloud(*hand, 512, 3);
  int with_candidates = 0, observed_only_candidates = 0;
  for (const Cluster& c : r->clusters) {
    const PointCloud points = SelectRows(r->objects_B, c.index);
    auto normals = EstimateNormals(points, f.frame.X_BC.translation(), options.target.normals);
    ASSERT_TRUE(normals.ok());
    auto hidden = CompleteOnTable(points, r->table_B);
    ASSERT_TRUE(hidden.ok());
    PointCloud all(points.rows() + hidden->points_B.rows(), 3), all_n(all.rows(), 3);
    all << points, hidden->points_B;
    all_n << normals->normals_B, hidden->normals_B;
    planning::CloudGraspOptions o;
    o.num_candidates = 20;
    o.table_z = -r->table_B.offset_m;
    o.measured_points = points.rows();
    auto grasps = planning::SampleCloudGrasps(all.data(), all_n.data(), all.rows(), gripper, o, 5);
    ASSERT_TRUE(grasps.ok()) << grasps.status();
    std::cout << "object of " << points.rows() << " points (+" << hidden->points_B.rows()
              << " inferred, height " << hidden->height_m << " m): " << grasps->size()
              << " candidates\n";
    with_candidates += grasps->empty() ? 0 : 1;
    o.measured_points = 0;
    planning::CloudGraspOptions observed_only = o;
    auto before = planning::SampleCloudGrasps(points.data(), normals->normals_B.data(),
                                              points.rows(), gripper, observed_only, 5);
    ASSERT_TRUE(before.ok());
    std::cout << "  observed only: " << before->size() << " candidates\n";
    observed_only_candidates += static_cast<int>(before->size());
  }
  // Seed 1's five objects: a bowl 18 cm across and two flat polyhedra
  // wider than the 8 cm opening every way cannot be grasped at all; the
  // other two can, and only with their far faces inferred.
  EXPECT_GE(with_candidates, 2);
  EXPECT_EQ(observed_only_candidates, 0);
}

}  // namespace
}  // namespace scn::perception
