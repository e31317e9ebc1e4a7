#include "planner/config.h"

#include <gtest/gtest.h>
#include <stdlib.h>

#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "core/world/workcell_layout.h"

namespace scn::planner {
namespace {

// Parses `args` into a fresh config; false (with the parser's message) when
// CLI11 refuses them.
bool Parse(std::vector<std::string> args, PlannerConfig* config, std::string* error = nullptr) {
  CLI::App app;
  AddPlannerFlags(&app, config);
  args.insert(args.begin(), "scn_planner");
  std::vector<const char*> argv;
  for (const std::string& a : args) argv.push_back(a.c_str());
  try {
    app.parse(static_cast<int>(argv.size()), argv.data());
  } catch (const CLI::ParseError& e) {
    if (error != nullptr) *error = e.what();
    return false;
  }
  return true;
}

TEST(PlannerConfigTest, FlagsReachThePolicyAndTheEpisode) {
  PlannerConfig c;
  ASSERT_TRUE(Parse({"--service", "s:1", "--driver", "d:2", "--rollouts", "12", "--weighted",
                     "--seed", "7", "--targets", "3", "--threshold", "0.3",
                     "--robot-threshold", "0.2", "--reach-ignores-target",
                     "--grasp-no-approach-sweep", "--out", "/tmp/x", "--no-pictures"},
                    &c));
  ASSERT_TRUE(FinalizePlannerConfig(&c).ok());
  EXPECT_EQ(c.service, "s:1");
  EXPECT_EQ(c.driver, "d:2");
  EXPECT_EQ(c.policy.mppi.rollouts, 12);
  EXPECT_EQ(c.policy.mppi.method, planning::MppiMethod::kWeighted);
  EXPECT_EQ(c.policy.mppi.seed, 7u);
  EXPECT_EQ(c.policy.seed, 7u);
  EXPECT_EQ(c.episode.noise_seed, 7u);
  EXPECT_EQ(c.policy.max_objects, 3);
  EXPECT_EQ(c.policy.thresholds.all, 0.3);
  EXPECT_EQ(c.policy.thresholds.configuration, 0.2);
  EXPECT_FALSE(c.policy.reach_avoids_target);
  EXPECT_FALSE(c.policy.grasp.sampler.sweep_target);
  EXPECT_EQ(c.episode.output_dir, "/tmp/x");
  EXPECT_FALSE(c.episode.pictures);
}

// This session's planning flags: the table plane, the arm check's gripper
// links, the sampler's floor and approaches, the normals, pad contacts.
TEST(PlannerConfigTest, GraspAndTableFlagsReachThePolicy) {
  PlannerConfig d;
  ASSERT_TRUE(Parse({}, &d));
  ASSERT_TRUE(FinalizePlannerConfig(&d).ok());
  EXPECT_TRUE(d.policy.table_plane_check);
  EXPECT_EQ(d.policy.grasp.gripper_links, planning::GripperLinksInArmCheck::kArmThreshold);
  EXPECT_TRUE(d.policy.pad_contacts_with_looks);
  EXPECT_TRUE(d.policy.clear_view_before_done);
  EXPECT_EQ(d.policy.look_when, planning::PolicyOptions::LookWhen::kAlways);
  EXPECT_EQ(d.policy.placed_share, 0);
  EXPECT_EQ(d.policy.retry_left, 1);
  EXPECT_FALSE(d.policy.scene_from_looks);
  EXPECT_FALSE(d.policy.placed_claims_nearest);
  EXPECT_EQ(d.policy.gripper_links_with_looks, planning::GripperLinksInArmCheck::kArmThreshold);
  EXPECT_EQ(d.policy.grasp.approach_threshold, 0);
  EXPECT_EQ(d.policy.grasp.probability_weight, 1.0);
  EXPECT_EQ(d.policy.placement.clearance_m, 0.03);
  EXPECT_FALSE(d.episode.perception.mirror_completion);
  EXPECT_TRUE(d.episode.perception.mirror.fill_walls);
  PlannerConfig c;
  ASSERT_TRUE(Parse({"--no-table-plane-check", "--grasp-arm-gripper-links", "gripper",
                     "--grasp-min-contact-height", "0.003", "--grasp-downward-first",
                     "--normal-radius", "0.01", "--no-grasp-pad-contacts", "--no-clear-view",
                     "--look-when", "no-grasp-or-miss", "--placed-share", "0.5",
                     "--retry-left", "2", "--looks-fuse-scene", "--placed-claims-nearest",
                     "--grasp-approach-threshold", "0.4",
                     "--grasp-arm-gripper-links-with-looks", "ignored",
                     "--grasp-probability-weight", "0", "--placement-clearance", "0",
                     "--mirror-completion", "--no-mirror-fill-walls"},
                    &c));
  ASSERT_TRUE(FinalizePlannerConfig(&c).ok());
  EXPECT_FALSE(c.policy.table_plane_check);
  EXPECT_EQ(c.policy.grasp.gripper_links, planning::GripperLinksInArmCheck::kGripperThreshold);
  EXPECT_EQ(c.policy.grasp.sampler.min_contact_height, 0.003);
  EXPECT_TRUE(c.policy.grasp.sampler.downward_first);
  EXPECT_EQ(c.episode.perception.target.normals.radius_m, 0.01);
  EXPECT_FALSE(c.policy.pad_contacts_with_looks);
  EXPECT_FALSE(c.policy.clear_view_before_done);
  EXPECT_EQ(c.policy.look_when, planning::PolicyOptions::LookWhen::kNoGraspOrMiss);
  EXPECT_EQ(c.policy.placed_share, 0.5);
  EXPECT_EQ(c.policy.retry_left, 2);
  EXPECT_TRUE(c.policy.scene_from_looks);
  EXPECT_TRUE(c.policy.placed_claims_nearest);
  EXPECT_EQ(c.policy.gripper_links_with_looks, planning::GripperLinksInArmCheck::kIgnored);
  EXPECT_EQ(c.policy.grasp.approach_threshold, 0.4);
  EXPECT_EQ(c.policy.grasp.probability_weight, 0.0);
  EXPECT_EQ(c.policy.placement.clearance_m, 0);
  EXPECT_TRUE(c.episode.perception.mirror_completion);
  EXPECT_FALSE(c.episode.perception.mirror.fill_walls);
  std::string error;
  PlannerConfig bad;
  EXPECT_FALSE(Parse({"--grasp-arm-gripper-links", "hand"}, &bad, &error));
  PlannerConfig both;
  ASSERT_TRUE(Parse({"--grasp-pad-contacts", "--no-grasp-pad-contacts"}, &both));
  EXPECT_FALSE(FinalizePlannerConfig(&both).ok());
}

// Renamed flags keep their old spelling for a release (docs/flags.md).
TEST(PlannerConfigTest, OldSpellingsAreAliases) {
  PlannerConfig c;
  ASSERT_TRUE(Parse({"--noise", "0.3", "--output", "/tmp/y", "--rpc-deadline-ms", "1234"}, &c));
  EXPECT_EQ(c.policy.mppi.noise, 0.3);
  EXPECT_EQ(c.episode.output_dir, "/tmp/y");
  EXPECT_EQ(c.deadline_ms, 1234);
  std::string error;
  EXPECT_FALSE(Parse({"--table-center-x", "0.62"}, &c, &error));  // gone: the driver says
}

TEST(PlannerConfigTest, EveryFlagHasAnEnvironmentMirrorTheCommandLineBeats) {
  ASSERT_EQ(setenv("SCN_ROLLOUTS", "33", 1), 0);
  ASSERT_EQ(setenv("SCN_SERVICE_REPLICAS", "a:1,b:2,c:3", 1), 0);
  ASSERT_EQ(setenv("SCN_MPPI_NOISE", "0.01", 1), 0);
  PlannerConfig from_env;
  ASSERT_TRUE(Parse({}, &from_env));
  EXPECT_EQ(from_env.policy.mppi.rollouts, 33);
  EXPECT_EQ(from_env.policy.mppi.noise, 0.01);
  EXPECT_EQ(from_env.service_replicas, (std::vector<std::string>{"a:1", "b:2", "c:3"}));
  PlannerConfig flag_wins;
  ASSERT_TRUE(Parse({"--rollouts", "5"}, &flag_wins));
  EXPECT_EQ(flag_wins.policy.mppi.rollouts, 5);
  unsetenv("SCN_ROLLOUTS");
  unsetenv("SCN_SERVICE_REPLICAS");
  unsetenv("SCN_MPPI_NOISE");
}

// --views: 0 by default (the single external view), the looks asked for
// otherwise, more than 8 refused.
TEST(PlannerConfigTest, ViewsDefaultToNoneAndAreBounded) {
  PlannerConfig none;
  ASSERT_TRUE(Parse({}, &none));
  ASSERT_TRUE(FinalizePlannerConfig(&none).ok());
  EXPECT_EQ(none.policy.views, 0);
  PlannerConfig two;
  ASSERT_TRUE(Parse({"--views", "2"}, &two));
  ASSERT_TRUE(FinalizePlannerConfig(&two).ok());
  EXPECT_EQ(two.policy.views, 2);
  PlannerConfig bad;
  std::string error;
  EXPECT_FALSE(Parse({"--views", "9"}, &bad, &error));
  EXPECT_NE(error.find("--views"), std::string::npos) << error;
}

TEST(PlannerConfigTest, ZoneAndVolumeParseOrAreRefused) {
  PlannerConfig c;
  ASSERT_TRUE(Parse({"--zone", "0.3 0.9 -0.5 0.5", "--volume", "0.6 0 0.1"}, &c));
  ASSERT_TRUE(FinalizePlannerConfig(&c).ok());
  EXPECT_EQ(c.policy.placement.zone_x_min, 0.3);
  EXPECT_EQ(c.policy.placement.zone_y_max, 0.5);
  ASSERT_TRUE(c.volume_center_override_B.has_value());
  EXPECT_EQ(c.volume_center_override_B->x(), 0.6);
  for (const std::vector<std::string>& bad :
       {std::vector<std::string>{"--zone", "0.3 0.9 -0.5"}, {"--zone", "0.3 0.9 -0.5 0.5 7"},
        {"--volume", "x y z"}}) {
    PlannerConfig b;
    ASSERT_TRUE(Parse(bad, &b));
    EXPECT_EQ(FinalizePlannerConfig(&b).code(), absl::StatusCode::kInvalidArgument) << bad[1];
  }
  PlannerConfig threshold;
  EXPECT_FALSE(Parse({"--threshold", "1.5"}, &threshold));
}

// The table and the scene volume come from the driver's base pose: the
// simulated workcell's gives the table centre 0.62 m ahead of the base; a
// base mounted elsewhere moves both.
TEST(PlannerConfigTest, TheTableAndVolumeFollowTheDriversBase) {
  PlannerConfig c;
  ASSERT_TRUE(FinalizePlannerConfig(&c).ok());
  const Pose X_BM = ApplyRobotBase(DefaultWorkcellLayout().X_WB, &c);
  EXPECT_NEAR((c.policy.placement.table.center_B - Vec3(0.62, 0, 0)).norm(), 0, 1e-12);
  EXPECT_NEAR((X_BM.translation() - Vec3(0.62, 0, 0)).norm(), 0, 1e-12);
  EXPECT_EQ(c.policy.placement.table.size_x, DefaultWorkcellLayout().table.size_x_m);
  const Pose X_WB_near(Eigen::Translation3d(-0.55, 0.0, 0.0));  // yaw 0, at the -x edge
  const Pose X_BM_near = ApplyRobotBase(X_WB_near, &c);
  EXPECT_NEAR((X_BM_near.translation() - Vec3(0.55, 0, 0)).norm(), 0, 1e-12);
  PlannerConfig given;
  ASSERT_TRUE(Parse({"--volume", "0.5 0.1 0"}, &given));
  ASSERT_TRUE(FinalizePlannerConfig(&given).ok());
  EXPECT_NEAR((ApplyRobotBase(X_WB_near, &given).translation() - Vec3(0.5, 0.1, 0)).norm(), 0,
              1e-12);
}

TEST(PlannerConfigTest, TheGivenGraspsProtocolIsAnExplicitChoice) {
  PlannerConfig perception;
  ASSERT_TRUE(Parse({}, &perception));
  ASSERT_TRUE(FinalizePlannerConfig(&perception).ok());
  EXPECT_EQ(perception.protocol, kProtocolPerception);
  EXPECT_FALSE(perception.policy.given_grasps);

  PlannerConfig given;
  ASSERT_TRUE(Parse({"--protocol", "given-grasps", "--given-grasps-per-object", "40", "--seed",
                     "9"},
                    &given));
  ASSERT_TRUE(FinalizePlannerConfig(&given).ok());
  EXPECT_TRUE(given.policy.given_grasps);
  EXPECT_EQ(given.given_grasps.grasps_per_object, 40);
  EXPECT_EQ(given.given_grasps.seed, 9u);
  // The driver samples for the gripper and pre-grasp grasp selection uses.
  EXPECT_EQ(given.given_grasps.opening, given.policy.grasp.sampler.opening);
  EXPECT_EQ(given.given_grasps.pregrasp_offset, given.policy.grasp.sampler.pregrasp_offset);

  PlannerConfig bad;
  std::string error;
  EXPECT_FALSE(Parse({"--protocol", "oracle"}, &bad, &error));
  EXPECT_NE(error.find("--protocol"), std::string::npos) << error;
  bad.protocol = "oracle";  // from code, past the parser
  EXPECT_EQ(FinalizePlannerConfig(&bad).code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::planner
