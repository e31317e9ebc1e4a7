#include "core/planning/rearrangement_policy.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <filesystem>
#include <set>

#include <string>

#include "core/planning/recording_scorer.h"
#include "core/robot/kinematics.h"
#include "tests/planning/planning_fakes.h"

namespace scn::planning {
namespace {

using panda::JointVector;
using Type = PolicyCommand::Type;

constexpr double kGraspMargin = 0.01;  // m: a grasp closes on the box when the TCP is this near it

Pose Hand(const JointVector& q, double w) {
  return panda::ForwardKinematics(q, w)[static_cast<int>(panda::Frame::kHand)];
}

// A robot that executes every command at once, a gripper, and one box on
// the table that rides in the hand once grasped.
struct FakeWorkcell {
  JointVector q = Eigen::Map<const JointVector>(panda::kInitialConfiguration);
  double width = 0;
  uint64_t completed = 0;
  std::optional<bool> grasp_result;
  Vec3 box_center{0.5, 0.0, 0.04};  // resting on z = 0
  Vec3 box_size{0.05, 0.05, 0.08};
  bool held = false;
  Pose X_HO = Pose::Identity();
  int fail_grasps = 0;         // the next grasps close on nothing
  bool drop_on_place = false;  // lose the object at the first placing motion
  double time = 0;
  // Looks: the wrist camera's mount, and what a look brings (the box seen
  // from two sides: more points) until `fail_looks` looks bring nothing.
  std::optional<Pose> X_HC_wrist;
  int fail_looks = 0;
  uint64_t looked_id = 0;
  ObservedObject looked;
  std::vector<float> looked_scene;  // what a look brings beside the target
  Perception perception;
  std::vector<PolicyCommand> log;
  // A second box that the arm hides from the camera everywhere but near
  // the start configuration (never graspable here: grasps close on the
  // first box only).
  std::optional<Vec3> hidden_box_center;
  // Once released, the box is seen only from its far end in x (the points
  // more than 4 cm past its centre): a placed object shows another side.
  bool far_end_after_release = false;
  int releases = 0;
  // The grid below the box is perceived as the table rather than as
  // background (the scene then holds nothing but the objects).
  bool grid_is_table = false;
  // The external camera's place and a wrist camera on the hand: what the
  // looks need.
  void AddWristCamera() {
    perception.camera_B = Vec3(1.8, 0, 1.0);
    X_HC_wrist = Pose(Eigen::Translation3d(0.07, 0, 0.05));
  }
  // More boxes, always seen, of box_size: a grasp on one makes it the box
  // above (the one that rides in the hand) and puts that one in its place.
  std::vector<Vec3> other_boxes;

  PolicyObservation Observe() {
    perception.background_B.clear();
    for (int i = 0; i < 20; ++i)
      for (int j = 0; j < 20; ++j) {
        perception.background_B.insert(perception.background_B.end(),
                                       {0.1f + 0.05f * i, -0.5f + 0.05f * j, 0.f});
      }
    if (grid_is_table) {
      perception.table_B = std::move(perception.background_B);
      perception.background_B.clear();
    }
    perception.objects.clear();
    if (!held) {
      ObservedObject o;
      testing::BoxCloud(box_center.x(), box_center.y(), 0.0, box_size, 100, 2, &o.points_B,
                        &o.normals_B);
      if (far_end_after_release && releases > 0) {
        ObservedObject far;
        for (size_t i = 0; i < o.points_B.size(); i += 3) {
          if (o.points_B[i] < box_center.x() + 0.04) continue;
          far.points_B.insert(far.points_B.end(), o.points_B.begin() + i, o.points_B.begin() + i + 3);
          far.normals_B.insert(far.normals_B.end(), o.normals_B.begin() + i,
                               o.normals_B.begin() + i + 3);
        }
        o = std::move(far);
      }
      perception.objects.push_back(std::move(o));
    }
    for (const Vec3& c : other_boxes) {
      ObservedObject o;
      testing::BoxCloud(c.x(), c.y(), 0.0, box_size, 100, 2, &o.points_B, &o.normals_B);
      perception.objects.push_back(std::move(o));
    }
    const JointVector start = Eigen::Map<const JointVector>(panda::kInitialConfiguration);
    if (hidden_box_center && (q - start).cwiseAbs().maxCoeff() < 0.1) {
      ObservedObject o;
      testing::BoxCloud(hidden_box_center->x(), hidden_box_center->y(), 0.0, box_size, 100, 2,
                        &o.points_B, &o.normals_B);
      perception.objects.push_back(std::move(o));
    }
    PolicyObservation obs;
    obs.time_s = time;
    obs.q = q;
    obs.finger_width = width;
    obs.completed_command_id = completed;
    obs.grasp_succeeded = grasp_result;
    obs.perception = &perception;
    obs.X_HC_wrist = X_HC_wrist;
    if (looked_id > 0 && completed == looked_id) {
      obs.looked_target = &looked;
      obs.looked_scene_B = &looked_scene;
    }
    time += 0.05;
    return obs;
  }

  void Execute(const PolicyCommand& c, PolicyState state) {
    log.push_back(c);
    switch (c.type) {
      case Type::kTrajectory:
        if (!c.trajectory.empty()) q = c.trajectory.back().q;
        if (held && drop_on_place && state == PolicyState::kPlace) {
          held = false;
          width = 0;
          box_center.z() = box_size.z() / 2;
        }
        break;
      case Type::kGripperMove:
        width = c.width;
        if (held) {  // released: the box drops onto the table below the hand
          held = false;
          ++releases;
          box_center = (Hand(q, width) * X_HO).translation();
          box_center.z() = box_size.z() / 2;
        }
        break;
      case Type::kGripperGrasp: {
        const Vec3 tcp = panda::TcpPose(q).translation();
        auto near = [&](const Vec3& c) {
          return ((tcp - c).cwiseAbs() - box_size / 2).maxCoeff() < kGraspMargin;
        };
        for (Vec3& other : other_boxes)
          if (!near(box_center) && near(other)) std::swap(other, box_center);
        const bool on_box = near(box_center);
        if (fail_grasps == 0 && on_box) {
          held = true;
          width = c.width;
          X_HO = Hand(q, width).inverse() * Pose(Eigen::Translation3d(box_center));
          grasp_result = true;
        } else {
          fail_grasps = std::max(0, fail_grasps - 1);
          width = 0;
          grasp_result = false;
        }
        break;
      }
      case Type::kLook:
        if (fail_looks > 0) {
          --fail_looks;
          looked_id = 0;
        } else {
          looked = ObservedObject();
          testing::BoxCloud(box_center.x(), box_center.y(), 0.0, box_size, 300, 5,
                            &looked.points_B, &looked.normals_B);
          looked_id = c.id;
        }
        break;
      default:
        break;
    }
    if (c.id > 0) completed = c.id;
    if (held) box_center = (Hand(q, width) * X_HO).translation();
  }
};

PolicyOptions TestOptions() {
  PolicyOptions o;
  o.mppi.rollouts = 50;  // the fake scorer is free everywhere: few rollouts suffice
  o.grasp.sampler.num_candidates = 60;
  o.placement.num_samples = 2000;
  o.placement.max_candidates = 20;
  o.seed = 3;
  return o;
}

// Runs the policy until it is done or `steps` run out.
void RunPolicy(RearrangementPolicy& policy, FakeWorkcell& cell, int steps) {
  for (int i = 0; i < steps && policy.state() != PolicyState::kDone; ++i) {
    auto cmd = policy.Step(cell.Observe());
    ASSERT_TRUE(cmd.ok()) << cmd.status();
    cell.Execute(*cmd, policy.state());
  }
}

std::vector<std::string> States(const RearrangementPolicy& policy) {
  std::vector<std::string> s;
  for (const auto& t : policy.transitions())
    s.push_back(std::string(PolicyStateName(t.from)) + ">" + PolicyStateName(t.to));
  return s;
}

std::vector<TransitionCause> Causes(const RearrangementPolicy& policy) {
  std::vector<TransitionCause> c;
  for (const auto& t : policy.transitions()) c.push_back(t.cause);
  return c;
}

TEST(RearrangementPolicyTest, MovesOneObjectThroughAllStates) {
  testing::FakeScorer scorer;
  auto policy = RearrangementPolicy::Create(&scorer, TestOptions());
  ASSERT_TRUE(policy.ok()) << policy.status();
  FakeWorkcell cell;
  const Vec3 start = cell.box_center;
  RunPolicy(*policy, cell, 400);
  ASSERT_EQ(policy->state(), PolicyState::kDone);
  EXPECT_EQ(policy->objects_done(), 1);
  const std::vector<std::string> expected = {"reach>grasp",   "grasp>lift",    "lift>place",
                                             "place>release", "release>reach", "reach>done"};
  EXPECT_EQ(States(*policy), expected);
  using C = TransitionCause;
  const std::vector<TransitionCause> causes = {C::kPregraspReached, C::kGrasped,
                                               C::kLifted,          C::kPlacementReached,
                                               C::kReleased,        C::kNoObjectsLeft};
  EXPECT_EQ(Causes(*policy), causes);
  double t = -1;
  for (const auto& tr : policy->transitions()) {
    EXPECT_FALSE(tr.detail.empty());
    EXPECT_GE(tr.time_s, t);
    t = tr.time_s;
  }
  EXPECT_GT((cell.box_center.head<2>() - start.head<2>()).norm(), 0.25);
  EXPECT_FALSE(cell.held);
  // The approach: one precise trajectory, the TCP on the straight line
  // from the pre-grasp to the grasp (after settling on the pre-grasp).
  bool saw_approach = false;
  for (const auto& c : cell.log) {
    if (c.type != Type::kTrajectory || std::string(c.purpose) != "approach") continue;
    saw_approach = true;
    ASSERT_GE(c.trajectory.size(), 10u);
    const size_t first = c.trajectory.size() - 10;
    const Vec3 a = panda::TcpPose(c.trajectory[first == 0 ? 0 : first - 1].q).translation();
    const Vec3 b = panda::TcpPose(c.trajectory.back().q).translation();
    EXPECT_GT((b - a).norm(), 0.05);  // the pre-grasp offset, 0.1 m
    for (size_t k = first; k < c.trajectory.size(); ++k) {
      EXPECT_TRUE(c.trajectory[k].precise);
      const Vec3 p = panda::TcpPose(c.trajectory[k].q).translation();
      EXPECT_LT((p - a).cross((b - a).normalized()).norm(), 1e-4) << "waypoint " << k;
    }
    break;
  }
  EXPECT_TRUE(saw_approach);
  // The reach's scene had the target in it; the last one, the move back to
  // the start before saying none is left, has everything perceived: the
  // background's 400 points and the moved box's 500.
  EXPECT_GT(*std::max_element(scorer.scene_sizes.begin(), scorer.scene_sizes.end()), 400);
  EXPECT_EQ(scorer.scene_points, 900);
  ASSERT_FALSE(cell.log.empty());
  bool cleared = false;
  for (const auto& c : cell.log)
    cleared = cleared || (c.type == Type::kTrajectory && std::string(c.purpose) == "clear the view");
  EXPECT_TRUE(cleared);
  // The held object was made known at the grasp and forgotten at the release;
  // the gripper stays.
  EXPECT_EQ(scorer.released, 1);
  EXPECT_EQ(scorer.objects.size(), 1u);
}

// views = 1: after the target is selected the arm reaches a viewpoint
// (MPPI, the target in the scene), asks for one look, and plans its grasps
// on what the look brought; without a wrist camera, or when the look
// brings nothing, it goes on with the first view.
TEST(RearrangementPolicyTest, LooksOnceBeforeSelectingGrasps) {
  for (const bool wrist : {true, false}) {
    for (const int fail_looks : {0, 1}) {
      SCOPED_TRACE(::testing::Message() << "wrist " << wrist << ", fail_looks " << fail_looks);
      testing::FakeScorer scorer;
      PolicyOptions o = TestOptions();
      o.views = 1;
      auto policy = RearrangementPolicy::Create(&scorer, o);
      ASSERT_TRUE(policy.ok()) << policy.status();
      FakeWorkcell cell;
      cell.perception.camera_B = Vec3(1.8, 0, 1.0);
      if (wrist) cell.X_HC_wrist = Pose(Eigen::Translation3d(0.07, 0, 0.05));
      cell.fail_looks = fail_looks;
      const Vec3 start = cell.box_center;
      RunPolicy(*policy, cell, 400);
      ASSERT_EQ(policy->state(), PolicyState::kDone);
      EXPECT_EQ(policy->objects_done(), 1);
      int looks = 0, look_motions = 0;
      size_t first_look = cell.log.size(), first_grasp = cell.log.size();
      for (size_t i = 0; i < cell.log.size(); ++i) {
        const PolicyCommand& c = cell.log[i];
        if (c.type == Type::kLook) {
          ++looks;
          first_look = std::min(first_look, i);
          EXPECT_TRUE(c.look_box_B.Contains(start));
        }
        if (c.type == Type::kTrajectory && std::string(c.purpose) == "look") ++look_motions;
        if (c.type == Type::kGripperGrasp) first_grasp = std::min(first_grasp, i);
      }
      EXPECT_EQ(looks, wrist ? 1 : 0);
      EXPECT_EQ(look_motions > 0, wrist);
      if (wrist) {
        EXPECT_LT(first_look, first_grasp);
      }
      // The same states as without a look: looks stay inside reach.
      const std::vector<std::string> expected = {"reach>grasp",   "grasp>lift",    "lift>place",
                                                 "place>release", "release>reach", "reach>done"};
      EXPECT_EQ(States(*policy), expected);
    }
  }
}

// With looks the grasps come from fused, edge-rounded surfaces: the
// sampler predicts the pads' first touches and measured contacts rank
// first on the looked-at target, unless the options say otherwise; on the
// external view's target neither.
// With scene_from_looks the scene the checker gets after a look holds the
// fused points beside the target in place of the external view's points
// in the looks' volume, and the rest of the external scene; without it the
// external scene stays.
TEST(RearrangementPolicyTest, TheFusedNeighboursReplaceTheSceneInTheLooksVolume) {
  for (const bool fuse : {true, false}) {
    SCOPED_TRACE(::testing::Message() << "scene_from_looks " << fuse);
    testing::FakeScorer scorer;
    PolicyOptions o = TestOptions();
    o.views = 1;
    o.scene_from_looks = fuse;
    auto policy = RearrangementPolicy::Create(&scorer, o);
    ASSERT_TRUE(policy.ok()) << policy.status();
    FakeWorkcell cell;
    cell.AddWristCamera();
    for (int i = 0; i < 37; ++i)
      cell.looked_scene.insert(cell.looked_scene.end(), {0.5f, 0.06f, 0.01f * i});
    RunPolicy(*policy, cell, 400);
    ASSERT_EQ(policy->state(), PolicyState::kDone);
    const PolicyCommand* look = nullptr;
    for (const PolicyCommand& c : cell.log)
      if (c.type == Type::kLook) look = &c;
    ASSERT_NE(look, nullptr);
    const std::vector<float>& background = cell.perception.background_B;
    int64_t outside = 0;
    for (size_t i = 0; i + 2 < background.size(); i += 3)
      outside +=
          look->look_box_B.Contains(Vec3(background[i], background[i + 1], background[i + 2])) ? 0
                                                                                               : 1;
    ASSERT_LT(outside, int64_t(background.size() / 3));  // some of the scene is in the volume
    const int64_t fused = outside + 37;
    const bool seen = std::count(scorer.scene_sizes.begin(), scorer.scene_sizes.end(), fused) > 0;
    EXPECT_EQ(seen, fuse);
  }
}

TEST(RearrangementPolicyTest, WithLooksTheSamplerPredictsPadContacts) {
  testing::FakeScorer scorer;
  PolicyOptions o = TestOptions();
  auto single = RearrangementPolicy::Create(&scorer, o);
  ASSERT_TRUE(single.ok()) << single.status();
  EXPECT_FALSE(single->looked_grasp_options().sampler.predict_pad_contacts);
  EXPECT_FALSE(single->looked_grasp_options().measured_contacts_first);
  o.views = 1;
  auto looking = RearrangementPolicy::Create(&scorer, o);
  ASSERT_TRUE(looking.ok()) << looking.status();
  EXPECT_TRUE(looking->looked_grasp_options().sampler.predict_pad_contacts);
  EXPECT_TRUE(looking->looked_grasp_options().measured_contacts_first);
  EXPECT_FALSE(looking->grasp_options().sampler.predict_pad_contacts);
  EXPECT_FALSE(looking->grasp_options().measured_contacts_first);
  o.pad_contacts_with_looks = false;
  auto pairs = RearrangementPolicy::Create(&scorer, o);
  ASSERT_TRUE(pairs.ok()) << pairs.status();
  EXPECT_FALSE(pairs->looked_grasp_options().sampler.predict_pad_contacts);
  // The hand and fingers' rule of the arm check, for the looked-at target only.
  o.gripper_links_with_looks = GripperLinksInArmCheck::kGripperThreshold;
  auto links = RearrangementPolicy::Create(&scorer, o);
  ASSERT_TRUE(links.ok()) << links.status();
  EXPECT_EQ(links->looked_grasp_options().gripper_links, GripperLinksInArmCheck::kGripperThreshold);
  EXPECT_EQ(links->grasp_options().gripper_links, GripperLinksInArmCheck::kArmThreshold);
}

int CountLooks(const FakeWorkcell& cell) {
  int looks = 0;
  for (const PolicyCommand& c : cell.log) looks += c.type == Type::kLook;
  return looks;
}

// look_when = kNoGrasp: a target the external view gives grasps is taken
// without a look; one it gives none gets its looks, and its grasps are
// selected again on what they brought. kNoGraspOrMiss also looks after a
// missed grasp, before the second attempt; kNoGrasp does not.
TEST(RearrangementPolicyTest, LooksOnDemandWaitForNoGraspOrAMiss) {
  using LookWhen = PolicyOptions::LookWhen;
  auto run = [](LookWhen when, bool grasps_from_first_view, int fail_grasps) {
    testing::FakeScorer scorer;
    // Before the look the gripper collides everywhere when the first view
    // is to give no grasp; the fused target the look brings has grasps.
    auto looked = std::make_shared<bool>(false);
    if (!grasps_from_first_view) {
      scorer.pose_probability = [looked](const Pose&, const ObjectHandle&) {
        return *looked ? 0.f : 1.f;
      };
    }
    PolicyOptions o = TestOptions();
    o.views = 1;
    o.look_when = when;
    auto policy = RearrangementPolicy::Create(&scorer, o);
    EXPECT_TRUE(policy.ok()) << policy.status();
    FakeWorkcell cell;
    cell.AddWristCamera();
    cell.fail_grasps = fail_grasps;
    for (int i = 0; i < 600 && policy->state() != PolicyState::kDone; ++i) {
      auto cmd = policy->Step(cell.Observe());
      EXPECT_TRUE(cmd.ok()) << cmd.status();
      if (!cmd.ok()) break;
      if (cmd->type == Type::kLook) *looked = true;
      cell.Execute(*cmd, policy->state());
    }
    EXPECT_EQ(policy->state(), PolicyState::kDone);
    EXPECT_EQ(policy->objects_done(), 1);
    return CountLooks(cell);
  };
  EXPECT_EQ(run(LookWhen::kNoGrasp, /*grasps_from_first_view=*/true, 0), 0);
  EXPECT_EQ(run(LookWhen::kNoGrasp, false, 0), 1);
  EXPECT_EQ(run(LookWhen::kNoGrasp, true, 1), 0);
  EXPECT_EQ(run(LookWhen::kNoGraspOrMiss, true, 1), 1);
  EXPECT_EQ(run(LookWhen::kAlways, true, 0), 1);
}

// gripper_check_with_target: the gripper poses are scored with the
// target's measured points in the scene, the arm at the same grasps without
// them; by default both without.
TEST(RearrangementPolicyTest, TheGripperCheckCanSeeTheTarget) {
  for (bool with_target : {false, true}) {
    testing::FakeScorer scorer;
    PolicyOptions o = TestOptions();
    o.gripper_check_with_target = with_target;
    auto policy = RearrangementPolicy::Create(&scorer, o);
    ASSERT_TRUE(policy.ok()) << policy.status();
    FakeWorkcell cell;
    auto cmd = policy->Step(cell.Observe());  // perceives and selects grasps
    ASSERT_TRUE(cmd.ok()) << cmd.status();
    ASSERT_FALSE(scorer.pose_call_scenes.empty());
    ASSERT_FALSE(scorer.config_call_scenes.empty());
    const int64_t gripper_scene = scorer.pose_call_scenes.front();
    const int64_t arm_scene = scorer.config_call_scenes.front();
    if (with_target) {
      EXPECT_GT(gripper_scene, arm_scene) << "the target's points join the gripper's scene";
    } else {
      EXPECT_EQ(gripper_scene, arm_scene);
    }
  }
}

// Before saying no object is left the arm goes back to where the episode
// started, clear of the camera, and perception looks again: an object the
// arm hid is then attempted. Off, or with max_objects moved, the episode
// ends with it unseen.
TEST(RearrangementPolicyTest, NoneLeftIsSaidOnlyWithTheArmOutOfTheView) {
  for (const int mode : {0, 1, 2}) {
    const bool clear = mode != 1;
    SCOPED_TRACE(::testing::Message() << "clear_view_before_done " << clear << ", max_objects "
                                      << (mode == 2 ? 1 : 0));
    testing::FakeScorer scorer;
    PolicyOptions o = TestOptions();
    o.clear_view_before_done = clear;
    if (mode == 2) o.max_objects = 1;
    auto policy = RearrangementPolicy::Create(&scorer, o);
    ASSERT_TRUE(policy.ok()) << policy.status();
    FakeWorkcell cell;
    cell.hidden_box_center = Vec3(0.45, 0.25, 0.04);
    // The first view (at the start) sees both; the first box is taken.
    RunPolicy(*policy, cell, 1500);
    ASSERT_EQ(policy->state(), PolicyState::kDone);
    EXPECT_EQ(policy->objects_done(), 1);
    const std::string last = policy->transitions().back().detail;
    EXPECT_NE(last.find(mode == 0 ? "2 attempted" : "1 attempted"), std::string::npos) << last;
    bool moved_back = false;
    for (const auto& c : cell.log)
      moved_back = moved_back || std::string(c.purpose) == "clear the view";
    EXPECT_EQ(moved_back, mode == 0);
  }
}

// A placed object seen from another side has its centroid more than
// object_match_distance from where the first view's centroid was put; its
// points still lie on its cloud where it was put, so it is not taken again.
// So is it when it claims the perceived object nearest where it was put,
// within its own extent (placed_claims_nearest).
TEST(RearrangementPolicyTest, APlacedObjectSeenFromAnotherSideIsNotTakenAgain) {
  for (const int mode : {0, 1, 2}) {
    const double share = mode == 0 ? 0.5 : 0.0;
    SCOPED_TRACE(::testing::Message()
                 << "placed_share " << share << ", placed_claims_nearest " << (mode == 1));
    testing::FakeScorer scorer;
    PolicyOptions o = TestOptions();
    o.placed_share = share;
    o.placed_claims_nearest = mode == 1;
    o.clear_view_before_done = false;
    auto policy = RearrangementPolicy::Create(&scorer, o);
    ASSERT_TRUE(policy.ok()) << policy.status();
    FakeWorkcell cell;
    cell.box_size = Vec3(0.14, 0.05, 0.08);  // grasped across its 5 cm
    cell.far_end_after_release = true;
    RunPolicy(*policy, cell, 1500);
    if (mode < 2) {
      EXPECT_EQ(policy->state(), PolicyState::kDone);
      EXPECT_EQ(cell.releases, 1);
    } else {
      EXPECT_GT(cell.releases, 1);  // the centroid test alone takes it again
    }
  }
}

// A lone box whose first grasps all collide is left with nothing placed
// since: retry_left_when_idle takes it again once nothing else is left,
// and the second selection finds it free.
TEST(RearrangementPolicyTest, WhenIdleAnObjectLeftIsTakenAgainWithNothingPlaced) {
  for (const bool idle : {false, true}) {
    SCOPED_TRACE(::testing::Message() << "retry_left_when_idle " << idle);
    testing::FakeScorer scorer;
    FakeWorkcell cell;
    // Every gripper pose collides until the box has been left once.
    bool refuse = true;
    scorer.pose_probability = [&refuse](const Pose&, const ObjectHandle&) {
      return refuse ? 1.f : 0.f;
    };
    PolicyOptions o = TestOptions();
    o.retry_left_when_idle = idle;
    o.clear_view_before_done = false;
    auto policy = RearrangementPolicy::Create(&scorer, o);
    ASSERT_TRUE(policy.ok()) << policy.status();
    for (int i = 0; i < 1500 && policy->state() != PolicyState::kDone; ++i) {
      auto cmd = policy->Step(cell.Observe());
      ASSERT_TRUE(cmd.ok()) << cmd.status();
      refuse = refuse && policy->transitions().empty();
      cell.Execute(*cmd, policy->state());
    }
    ASSERT_EQ(policy->state(), PolicyState::kDone);
    const auto causes = Causes(*policy);
    ASSERT_FALSE(causes.empty());
    EXPECT_EQ(causes[0], TransitionCause::kNoGraspFound);
    EXPECT_EQ(policy->objects_done(), idle ? 1 : 0);
    EXPECT_EQ(cell.releases, idle ? 1 : 0);
  }
}

// A checker that calls the held box colliding near the table makes the
// placement centimetres up; released there, the box falls to the table.
// Seen lower than where its centroid was put, it is still the placed box.
// With placed_match_xy it is still the placed box; the 3-D test takes it
// again.
TEST(RearrangementPolicyTest, APlacedObjectFallenFromItsReleaseIsNotTakenAgain) {
  for (const bool xy : {true, false}) {
    SCOPED_TRACE(::testing::Message() << "placed_match_xy " << xy);
    testing::FakeScorer scorer;
    FakeWorkcell cell;  // an 8 cm box: its centroid rests 4 cm up
    scorer.pose_probability = [&cell](const Pose& X, const ObjectHandle&) {
      return cell.held && X.translation().z() < 0.11 ? 1.f : 0.f;
    };
    PolicyOptions o = TestOptions();
    o.clear_view_before_done = false;
    o.placed_match_xy = xy;
    auto policy = RearrangementPolicy::Create(&scorer, o);
    ASSERT_TRUE(policy.ok()) << policy.status();
    RunPolicy(*policy, cell, 1500);
    EXPECT_EQ(policy->state(), PolicyState::kDone);
    if (xy) {
      EXPECT_EQ(cell.releases, 1);
    } else {
      EXPECT_GT(cell.releases, 1);
    }
  }
}

// A box whose grasps its neighbour refuses is left, and taken again once
// the neighbour has been placed elsewhere (retry_left); never without it.
TEST(RearrangementPolicyTest, AnObjectLeftIsTakenAgainOnceANeighbourMoved) {
  for (const int retry : {1, 0}) {
    SCOPED_TRACE(::testing::Message() << "retry_left " << retry);
    FakeWorkcell cell;
    cell.other_boxes = {Vec3(0.5, 0.25, 0.04)};
    const Vec3 first = cell.box_center;
    testing::FakeScorer scorer;
    // Until something has been released, every gripper pose near the first
    // box collides (its neighbour's fault, as the checker would say).
    scorer.pose_probability = [&cell, first](const Pose& X, const ObjectHandle&) {
      return cell.releases == 0 && (X.translation() - first).norm() < 0.15 ? 1.f : 0.f;
    };
    PolicyOptions o = TestOptions();
    o.retry_left = retry;
    o.clear_view_before_done = false;
    // The fake cell's placement zone is small: a neighbour set down clear
    // of the scene leaves the first box no free spot within reach.
    o.placement.clearance_m = 0;
    auto policy = RearrangementPolicy::Create(&scorer, o);
    ASSERT_TRUE(policy.ok()) << policy.status();
    RunPolicy(*policy, cell, 3000);
    ASSERT_EQ(policy->state(), PolicyState::kDone);
    const auto causes = Causes(*policy);
    ASSERT_FALSE(causes.empty());
    EXPECT_EQ(causes[0], TransitionCause::kNoGraspFound);
    EXPECT_EQ(policy->objects_done(), retry > 0 ? 2 : 1);
    EXPECT_EQ(cell.releases, retry > 0 ? 2 : 1);
    if (retry > 0) {
      EXPECT_EQ(policy->transitions()[1].object, 1);
    }
  }
}

// A checker that calls the held object colliding below 5 cm over its rest
// gets a placement that high; with place_lower_to_m the hand then moves
// straight down until the object is that far above its rest, and opens
// there. Without it the object is released where the placement was reached.
TEST(RearrangementPolicyTest, AClearPlacementIsSetDownToJustAboveTheRest) {
  const double rest_z = FakeWorkcell().box_center.z();
  for (const double lower_to : {0.0, 0.01}) {
    SCOPED_TRACE(lower_to);
    testing::FakeScorer scorer;
    scorer.pose_probability = [rest_z](const Pose& X, const ObjectHandle& object) {
      return object.id != "fake-1" && X.translation().z() < rest_z + 0.05 ? 1.f : 0.f;
    };
    PolicyOptions o = TestOptions();
    o.place_lower_to_m = lower_to;
    auto policy = RearrangementPolicy::Create(&scorer, o);
    ASSERT_TRUE(policy.ok()) << policy.status();
    FakeWorkcell cell;
    cell.grid_is_table = true;
    // The object's height over its rest when the fingers open, and the
    // set-down that came before.
    double released_above_rest = -1;
    const PolicyCommand* set_down = nullptr;
    for (int i = 0; i < 400 && policy->state() != PolicyState::kDone; ++i) {
      auto cmd = policy->Step(cell.Observe());
      ASSERT_TRUE(cmd.ok()) << cmd.status();
      if (cmd->type == Type::kGripperMove && cell.held)
        released_above_rest = (Hand(cell.q, cell.width) * cell.X_HO).translation().z() - rest_z;
      cell.Execute(*cmd, policy->state());
      if (cmd->type == Type::kTrajectory && std::string(cmd->purpose) == "set down")
        set_down = &cell.log.back();
    }
    EXPECT_EQ(policy->objects_done(), 1);
    ASSERT_GE(released_above_rest, 0);
    if (lower_to == 0) {
      EXPECT_EQ(set_down, nullptr);
      EXPECT_GT(released_above_rest, 0.03);  // where the placement was reached
    } else {
      ASSERT_NE(set_down, nullptr);
      EXPECT_NEAR(released_above_rest, lower_to, 0.003);
      // Straight down: the TCP keeps its x-y.
      const Vec3 a = panda::TcpPose(set_down->trajectory.front().q).translation();
      const Vec3 b = panda::TcpPose(set_down->trajectory.back().q).translation();
      EXPECT_LT((b - a).head<2>().norm(), 1e-3);
      EXPECT_LT(b.z(), a.z() - 0.03);
    }
  }
}

TEST(RearrangementPolicyTest, ClosedOnNothingGoesBackToReach) {
  testing::FakeScorer scorer;
  auto policy = RearrangementPolicy::Create(&scorer, TestOptions());
  FakeWorkcell cell;
  cell.fail_grasps = 1;
  RunPolicy(*policy, cell, 600);
  const auto s = States(*policy);
  ASSERT_GE(s.size(), 3u);
  EXPECT_EQ(s[0], "reach>grasp");
  EXPECT_EQ(s[1], "grasp>reach");
  EXPECT_EQ(policy->transitions()[1].cause, TransitionCause::kGraspMissed);
  EXPECT_NE(policy->transitions()[1].detail.find("closed on nothing"), std::string::npos);
  // The miss: open, then straight back to the pre-grasp (a discrete
  // trajectory ending precisely) before any MPPI plan.
  size_t grasp = 0;
  while (grasp < cell.log.size() && cell.log[grasp].type != Type::kGripperGrasp) ++grasp;
  ASSERT_LT(grasp + 2, cell.log.size());
  EXPECT_EQ(cell.log[grasp + 1].type, Type::kGripperMove);
  EXPECT_GT(cell.log[grasp + 1].width, 0.07);
  const auto& back = cell.log[grasp + 2];
  EXPECT_EQ(back.type, Type::kTrajectory);
  EXPECT_NE(back.id, 0u);
  ASSERT_FALSE(back.trajectory.empty());
  EXPECT_TRUE(back.trajectory.back().precise);
  EXPECT_EQ(policy->objects_done(), 1);  // the second attempt succeeds
  EXPECT_EQ(policy->state(), PolicyState::kDone);
}

TEST(RearrangementPolicyTest, DroppedWhilePlacingGoesBackToReach) {
  testing::FakeScorer scorer;
  auto policy = RearrangementPolicy::Create(&scorer, TestOptions());
  FakeWorkcell cell;
  cell.drop_on_place = true;
  RunPolicy(*policy, cell, 60);
  const auto s = States(*policy);
  // Dropped twice (max_grasp_attempts = 2): back to reach, then the next object.
  std::vector<size_t> drops;
  for (size_t i = 0; i < s.size(); ++i)
    if (s[i] == "place>reach") drops.push_back(i);
  ASSERT_GE(drops.size(), 2u);
  const auto& first = policy->transitions()[drops[0]];
  const auto& second = policy->transitions()[drops[1]];
  EXPECT_EQ(first.cause, TransitionCause::kObjectDropped);
  EXPECT_EQ(second.cause, TransitionCause::kObjectDropped);
  EXPECT_NE(first.detail.find("dropped"), std::string::npos);
  EXPECT_EQ(first.detail.find("attempts used"), std::string::npos);
  EXPECT_NE(second.detail.find("2 attempts used"), std::string::npos);
  EXPECT_EQ(first.object, 0);
  EXPECT_EQ(second.object, 0);
  EXPECT_EQ(s[drops[0] + 1], "reach>grasp");
}

TEST(RearrangementPolicyTest, NoProgressMovesToTheNextObject) {
  testing::FakeScorer scorer;
  // Grasp checks (small batches) pass; every MPPI batch collides.
  scorer.config_probability = [](const double*, const ConfigurationQuery& q) {
    return q.num_configs >= 1000 ? 1.f : 0.f;
  };
  PolicyOptions o = TestOptions();
  o.max_no_progress = 5;
  auto policy = RearrangementPolicy::Create(&scorer, o);
  FakeWorkcell cell;
  RunPolicy(*policy, cell, 100);
  const auto s = States(*policy);
  ASSERT_EQ(s.size(), 2u);
  EXPECT_EQ(s[0], "reach>reach");
  EXPECT_EQ(policy->transitions()[0].cause, TransitionCause::kNoProgress);
  EXPECT_NE(policy->transitions()[0].detail.find("no progress for 5"), std::string::npos);
  EXPECT_EQ(s[1], "reach>done");
  EXPECT_EQ(policy->objects_done(), 0);
  ASSERT_TRUE(policy->last_mppi().has_value());
  EXPECT_TRUE(policy->last_mppi()->trajectory.empty());
}

TEST(RearrangementPolicyTest, NoGraspFoundMovesToTheNextObject) {
  testing::FakeScorer scorer;
  // Every gripper pose collides: grasp selection keeps no plan.
  scorer.pose_probability = [](const Pose&, const ObjectHandle&) { return 1.f; };
  auto policy = RearrangementPolicy::Create(&scorer, TestOptions());
  ASSERT_TRUE(policy.ok()) << policy.status();
  FakeWorkcell cell;
  RunPolicy(*policy, cell, 20);
  const std::vector<std::string> expected = {"reach>reach", "reach>done"};
  EXPECT_EQ(States(*policy), expected);
  const std::vector<TransitionCause> causes = {TransitionCause::kNoGraspFound,
                                               TransitionCause::kNoObjectsLeft};
  EXPECT_EQ(Causes(*policy), causes);
  EXPECT_EQ(policy->transitions()[0].detail.rfind("no grasp found (", 0), 0u);
  EXPECT_EQ(policy->objects_done(), 0);
}

TEST(RearrangementPolicyTest, RejectsBadInput) {
  testing::FakeScorer scorer;
  EXPECT_FALSE(RearrangementPolicy::Create(nullptr).ok());
  PolicyOptions o;
  o.max_no_progress = 0;
  EXPECT_EQ(RearrangementPolicy::Create(&scorer, o).status().code(),
            absl::StatusCode::kInvalidArgument);
  for (const double share : {-0.1, 1.5, std::nan("")}) {
    PolicyOptions bad;
    bad.placed_share = share;
    EXPECT_EQ(RearrangementPolicy::Create(&scorer, bad).status().code(),
              absl::StatusCode::kInvalidArgument);
  }
  PolicyOptions no_voxel;
  no_voxel.placed_voxel_m = 0;
  EXPECT_EQ(RearrangementPolicy::Create(&scorer, no_voxel).status().code(),
            absl::StatusCode::kInvalidArgument);
  PolicyOptions negative_retry;
  negative_retry.retry_left = -1;
  EXPECT_EQ(RearrangementPolicy::Create(&scorer, negative_retry).status().code(),
            absl::StatusCode::kInvalidArgument);
  auto policy = RearrangementPolicy::Create(&scorer, TestOptions());
  PolicyObservation obs;
  obs.q[0] = std::nan("");
  EXPECT_FALSE(policy->Step(obs).ok());
  EXPECT_EQ(policy->state(), PolicyState::kReach);
  // No perception yet: wait.
  PolicyObservation wait;
  wait.q = Eigen::Map<const JointVector>(panda::kInitialConfiguration);
  auto cmd = policy->Step(wait);
  ASSERT_TRUE(cmd.ok());
  EXPECT_EQ(cmd->type, Type::kNone);
}

// Through a recording scorer the episode is the same, and every question
// the policy asks is recorded with the kind of the module that asked it.
TEST(RearrangementPolicyTest, RecordedEpisodeIsUnchangedAndTagged) {
  testing::FakeScorer plain_scorer, inner;
  auto plain = RearrangementPolicy::Create(&plain_scorer, TestOptions());
  ASSERT_TRUE(plain.ok());
  FakeWorkcell plain_cell;
  RunPolicy(*plain, plain_cell, 400);

  RecordingOptions record;
  record.dir = (std::filesystem::temp_directory_path() / "scn-policy-recording").string();
  auto recorder = RecordingScorer::Create(&inner, record);
  ASSERT_TRUE(recorder.ok());
  auto policy = RearrangementPolicy::Create(recorder->get(), TestOptions());
  ASSERT_TRUE(policy.ok());
  FakeWorkcell cell;
  RunPolicy(*policy, cell, 400);
  EXPECT_EQ(States(*policy), States(*plain));
  EXPECT_EQ(Causes(*policy), Causes(*plain));
  EXPECT_EQ(cell.log.size(), plain_cell.log.size());
  EXPECT_EQ(cell.box_center, plain_cell.box_center);
  ASSERT_TRUE((*recorder)->Close().ok());

  auto log = ReadQueryLog((*recorder)->path());
  ASSERT_TRUE(log.ok()) << log.status();
  std::set<int> pose_kinds, config_kinds;
  for (const PoseQuestion& q : log->pose_questions)
    pose_kinds.insert(q.kinds.begin(), q.kinds.end());
  for (const ConfigQuestion& q : log->config_questions)
    config_kinds.insert(q.kinds.begin(), q.kinds.end());
  using K = QuestionKind;
  EXPECT_EQ(pose_kinds, (std::set<int>{int(K::kGripperAtGrasp), int(K::kGripperApproach),
                                       int(K::kPlacementObjectPoses)}));
  EXPECT_EQ(config_kinds, (std::set<int>{int(K::kArmAtGrasp), int(K::kMppiRollouts),
                                         int(K::kPlacementArm)}));
  // The gripper first, then the held object.
  EXPECT_EQ(log->objects.size(), 2u);
  EXPECT_EQ(log->scenes.size(), static_cast<size_t>(inner.scene_calls));
}

}  // namespace
}  // namespace scn::planning
