#include "planner/recorder.h"

#include <gtest/gtest.h>

#include <string>

#include "core/common/file_io.h"
#include "core/robot/kinematics.h"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "tests/common/test_files.h"
#include "tests/record/mcap_test_reader.h"

namespace scn::planner {
namespace {

// A real cell: no ground truth, so no /sim/ channel; contacts at their
// links, a motion without contacts deleting them.
TEST(EpisodeRecorder, ContactsAtTheirLinksAndNoSimChannelsWithoutTruth) {
  const std::string path = testing::MakeTempDir("recorder") + "/r.mcap";
  RecorderOptions options;
  options.path = path;
  auto recorder = EpisodeRecorder::Create(options, panda::LinkCollisionModel::BuiltIn());
  ASSERT_TRUE(recorder.ok()) << recorder.status();
  client::RobotJointState state;
  for (int j = 0; j < 7; ++j) state.q[j] = panda::kInitialConfiguration[j];
  state.finger_width = 0.04;
  (*recorder)->OnJointState(state);
  client::TrajectoryResult motion;
  motion.final_state = state;
  client::SimContact hand, held;
  hand.link = "hand";
  hand.depth_m = 0.01;
  held.link = "held";
  motion.contacts = {hand, held};
  (*recorder)->OnMotion(motion);
  motion.contacts.clear();
  (*recorder)->OnMotion(motion);
  (*recorder)->OnMotion(motion);  // nothing to delete twice
  ASSERT_TRUE((*recorder)->Close().ok());
  EXPECT_GT((*recorder)->seconds(), 0);

  const testing::McapTestFile f = testing::ReadMcapForTest(ReadFile(path).value());
  for (const std::string& p : f.problems) ADD_FAILURE() << p;
  for (const auto& [id, c] : f.channels) EXPECT_NE(c.topic.rfind("/sim/", 0), 0u) << c.topic;
  EXPECT_EQ(f.On("/robot/links").size(), 1u);
  EXPECT_EQ(f.On("/tf").size(), 4u);  // the state and three motions' ends

  const auto contacts = f.On("/planner/contacts");
  ASSERT_EQ(contacts.size(), 2u);
  foxglove::SceneUpdate drawn, deleted;
  ASSERT_TRUE(drawn.ParseFromString(contacts[0]->data));
  ASSERT_TRUE(deleted.ParseFromString(contacts[1]->data));
  ASSERT_EQ(drawn.entities_size(), 1);
  ASSERT_EQ(drawn.entities(0).spheres_size(), 2);
  const auto X_BF = panda::ForwardKinematics(state.q, state.finger_width);
  const Vec3 p_hand = X_BF[static_cast<int>(panda::Frame::kHand)].translation();
  const Vec3 p_tcp = X_BF[static_cast<int>(panda::Frame::kTcp)].translation();
  const auto& s0 = drawn.entities(0).spheres(0);
  const auto& s1 = drawn.entities(0).spheres(1);
  EXPECT_NEAR(s0.pose().position().x(), p_hand.x(), 1e-9);
  EXPECT_NEAR(s0.pose().position().z(), p_hand.z(), 1e-9);
  EXPECT_NEAR(s0.size().x(), 0.02 + 4 * 0.01, 1e-12);  // grows with depth
  EXPECT_NEAR(s1.pose().position().y(), p_tcp.y(), 1e-9);
  EXPECT_NEAR(s1.size().x(), 0.02, 1e-12);
  ASSERT_EQ(deleted.deletions_size(), 1);
  EXPECT_EQ(deleted.deletions(0).id(), "contacts");
  EXPECT_EQ(deleted.entities_size(), 0);
}

TEST(EpisodeRecorder, AFileThatCannotBeMadeIsAnError) {
  RecorderOptions options;
  options.path = "/nonexistent-dir/r.mcap";
  EXPECT_EQ(EpisodeRecorder::Create(options, panda::LinkCollisionModel::BuiltIn()).status().code(),
            absl::StatusCode::kInternal);
}

}  // namespace
}  // namespace scn::planner
