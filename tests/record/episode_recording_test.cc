// scn_planner --record end to end: the real scn_server (point-distance
// checker), scn_sim_driver (one object) and scn_planner as processes on
// loopback; the recording is read back by the test's own MCAP reader and
// decoded with the Foxglove protobuf types. The file stays at
// SCN_RECORDED_EPISODE for the independent readers that run after this
// test (the Node reader and the browser viewer test, tests/record).
#include <google/protobuf/descriptor.pb.h>
#include <gtest/gtest.h>

#include <chrono>
#include <filesystem>
#include <memory>
#include <set>
#include <string>

#include "core/common/child_process.h"
#include "core/common/file_io.h"
#include "foxglove/FrameTransforms.pb.h"
#include "foxglove/Log.pb.h"
#include "foxglove/PointCloud.pb.h"
#include "foxglove/RawImage.pb.h"
#include "foxglove/SceneUpdate.pb.h"
#include "tests/common/test_files.h"
#include "tests/record/mcap_test_reader.h"

namespace scn {
namespace {

using namespace std::chrono_literals;

std::unique_ptr<ChildProcess> Start(const std::string& dir, const std::string& name,
                                    std::vector<std::string> args, bool port) {
  auto child = ChildProcess::Start(std::move(args), dir + "/" + name + ".log",
                                   port ? dir + "/" + name + ".port" : "", 60s);
  EXPECT_TRUE(child.ok()) << name << ": " << child.status();
  return child.ok() ? std::move(*child) : nullptr;
}

template <typename T>
T Decode(const testing::McapTestMessage* m) {
  T msg;
  EXPECT_TRUE(msg.ParseFromString(m->data));
  return msg;
}

TEST(EpisodeRecording, PlannerRecordsEveryStreamAReaderNeeds) {
  const std::string dir = testing::MakeTempDir("scn_recording");
  auto server = Start(dir, "server",
                      {SCN_SERVER_BIN, "--listen", "127.0.0.1:0", "--metrics-listen", "",
                       "--port-file", dir + "/server.port", "--checkers", "point-distance",
                       "--pd-clearance", "0.003", "--pd-max-object-points", "256",
                       "--robot-points-per-link", "64", "--workers", "2", "--no-log-requests"},
                      true);
  auto driver = Start(dir, "driver",
                      {SCN_SIM_DRIVER_BIN, "--listen", "127.0.0.1:0", "--port-file",
                       dir + "/driver.port", "--real-time-factor", "0", "--seed", "4",
                       "--num-objects", "1"},
                      true);
  ASSERT_TRUE(server && driver);
  const std::string path = SCN_RECORDED_EPISODE;
  std::filesystem::remove(path);
  auto planner = Start(dir, "planner",
                       {SCN_PLANNER_BIN, "--service", server->target(), "--driver",
                        driver->target(), "--targets", "1", "--rollouts", "40", "--horizon", "20",
                        "--checks-per-segment", "3", "--seed", "1", "--time-limit", "150",
                        "--no-pictures", "--record", path},
                       false);
  ASSERT_TRUE(planner);
  const absl::StatusOr<int> code = planner->Wait(170s);
  const std::string log = testing::ReadFileOrEmpty(dir + "/planner.log");
  ASSERT_TRUE(code.ok() && *code == 0) << log;
  EXPECT_NE(log.find("recording took"), std::string::npos) << log;

  const testing::McapTestFile f = testing::ReadMcapForTest(ReadFile(path).value_or(""));
  for (const std::string& p : f.problems) ADD_FAILURE() << p;
  EXPECT_EQ(f.library, "scn_planner");

  // Every schema is protobuf, a FileDescriptorSet with its imports.
  for (const auto& [id, s] : f.schemas) {
    EXPECT_EQ(s.encoding, "protobuf") << s.name;
    google::protobuf::FileDescriptorSet set;
    ASSERT_TRUE(set.ParseFromString(s.data)) << s.name;
    std::set<std::string> files;
    for (const auto& file : set.file()) {
      for (const std::string& dep : file.dependency())
        EXPECT_TRUE(files.count(dep)) << s.name << ": " << file.name() << " imports " << dep
                                      << " before it is in the set";
      files.insert(file.name());
    }
    EXPECT_TRUE(files.count("google/protobuf/timestamp.proto") || s.name == "foxglove.FrameTransforms" ||
                s.name == "foxglove.SceneUpdate")
        << s.name;
  }
  for (const auto& [id, c] : f.channels) EXPECT_EQ(c.encoding, "protobuf") << c.topic;

  const char* topics[] = {"/tf", "/robot/links", "/camera/depth", "/perception/scene",
                          "/perception/objects", "/perception/completed", "/perception/target",
                          "/service/scene", "/planner/grasps", "/planner/mppi", "/planner/zone",
                          "/planner/log", "/sim/objects"};
  for (const char* t : topics) EXPECT_FALSE(f.On(t).empty()) << "no messages on " << t;

  // The robot: every Panda frame under base, world above it; the arm moves.
  const auto tf = f.On("/tf");
  ASSERT_GE(tf.size(), 10u);
  std::set<std::string> children;
  const auto first = Decode<foxglove::FrameTransforms>(tf.front());
  for (const auto& t : first.transforms()) children.insert(t.child_frame_id());
  for (const char* frame : {"base", "link1", "link7", "hand", "tcp", "leftfinger", "rightfinger"})
    EXPECT_TRUE(children.count(frame)) << frame;
  const auto last = Decode<foxglove::FrameTransforms>(tf.back());
  auto tcp_x = [](const foxglove::FrameTransforms& m) {
    for (const auto& t : m.transforms())
      if (t.child_frame_id() == "tcp") return t.translation().x() + 10 * t.translation().y();
    return 0.0;
  };
  EXPECT_NE(tcp_x(first), tcp_x(last));
  const auto links = Decode<foxglove::SceneUpdate>(f.On("/robot/links").front());
  EXPECT_GE(links.entities_size(), 10);
  for (const auto& e : links.entities()) {
    ASSERT_EQ(e.triangles_size(), 1) << e.id();
    EXPECT_EQ(e.triangles(0).indices_size() % 3, 0);
    EXPECT_GT(e.triangles(0).points_size(), 3);
  }

  // Depth: 32FC1, the frame's size.
  const auto depth = Decode<foxglove::RawImage>(f.On("/camera/depth").front());
  EXPECT_EQ(depth.encoding(), "32FC1");
  EXPECT_EQ(depth.frame_id(), "camera");
  EXPECT_EQ(depth.data().size(), size_t(depth.width()) * depth.height() * 4);
  EXPECT_EQ(depth.step(), depth.width() * 4);

  // Clouds: x, y, z float32, whole points, the scene larger than its objects.
  const auto scene = Decode<foxglove::PointCloud>(f.On("/perception/scene").front());
  const auto objects = Decode<foxglove::PointCloud>(f.On("/perception/objects").front());
  const auto sent = Decode<foxglove::PointCloud>(f.On("/service/scene").front());
  for (const auto* c : {&scene, &objects, &sent}) {
    EXPECT_EQ(c->point_stride(), 12u);
    ASSERT_EQ(c->fields_size(), 3);
    EXPECT_EQ(c->fields(2).name(), "z");
    EXPECT_EQ(c->fields(2).type(), foxglove::PackedElementField::FLOAT32);
    EXPECT_EQ(c->data().size() % 12, 0u);
    EXPECT_EQ(c->frame_id(), "base");
  }
  EXPECT_GT(scene.data().size(), objects.data().size());
  EXPECT_GT(objects.data().size(), 0u);

  // Rollouts: many thin strips and one bold plan.
  const auto mppi = Decode<foxglove::SceneUpdate>(f.On("/planner/mppi").front());
  ASSERT_EQ(mppi.entities_size(), 1);
  EXPECT_GT(mppi.entities(0).lines_size(), 5);

  // Transitions: reach -> grasp with its cause, in order of the episode.
  bool pregrasp = false;
  for (const auto* m : f.On("/planner/log")) {
    const auto l = Decode<foxglove::Log>(m);
    if (l.message().find("reach -> grasp (pregrasp_reached") != std::string::npos) pregrasp = true;
  }
  EXPECT_TRUE(pregrasp);

  // Messages on each channel in time order, sequence numbers counting up.
  for (const auto& [id, c] : f.channels) {
    uint64_t t = 0;
    uint32_t seq = 0;
    for (const auto* m : f.On(c.topic)) {
      EXPECT_GE(m->log_time, t) << c.topic;
      EXPECT_EQ(m->sequence, seq++) << c.topic;
      t = m->log_time;
    }
  }
}

}  // namespace
}  // namespace scn
