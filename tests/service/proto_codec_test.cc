// The proto codec on its own: request decoding and validation, response
// encoding, with no server.
#include "server/proto_codec.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>
#include <vector>

#include "core/geometry/pose.h"
#include "scn/collision/v1/collision_service.pb.h"

namespace scn::service {
namespace {

void Identity(google::protobuf::RepeatedField<float>* f, float tx = 0, float ty = 0,
              float tz = 0) {
  for (float v : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, tx, ty, tz}) f->Add(v);
}

v1::QueryRequest PoseRequest(int poses) {
  v1::QueryRequest req;
  req.set_request_id(7);
  req.set_scene_id("scene-abc");
  req.mutable_poses()->set_object_id("object-def");
  for (int i = 0; i < poses; ++i) Identity(req.mutable_poses()->mutable_poses(), 0, 0, 0.1f * i);
  return req;
}

v1::QueryRequest RobotRequest(int configs) {
  v1::QueryRequest req;
  req.set_scene_id("scene-abc");
  for (int i = 0; i < 7 * configs; ++i) req.mutable_robot()->add_joints(0.1);
  return req;
}

absl::Status Decode(const v1::QueryRequest& req, const ServerConfig& config = {}) {
  RequestInfo info;
  return DecodeQuery(req, config, &info).status();
}

void ExpectInvalid(const absl::Status& st, const std::string& needle) {
  EXPECT_EQ(st.code(), absl::StatusCode::kInvalidArgument) << st;
  EXPECT_NE(std::string(st.message()).find(needle), std::string::npos) << st;
}

TEST(ProtoCodec, PoseQueryDecodesToViewsIntoTheMessage) {
  const v1::QueryRequest req = PoseRequest(3);
  RequestInfo info;
  auto spec = DecodeQuery(req, ServerConfig{}, &info);
  ASSERT_TRUE(spec.ok()) << spec.status();
  EXPECT_FALSE(spec->robot);
  EXPECT_EQ(spec->scene_id, "scene-abc");
  EXPECT_EQ(spec->object_id, "object-def");
  EXPECT_EQ(spec->poses.n, 3);
  EXPECT_EQ(spec->poses.poses_W, req.poses().poses().data());
  EXPECT_FALSE(spec->threshold.has_value());
  EXPECT_EQ(info.request_id, 7u);
  EXPECT_EQ(info.n, 3);
}

TEST(ProtoCodec, PoseQueryErrorsNameTheField) {
  v1::QueryRequest req = PoseRequest(1);
  req.mutable_poses()->mutable_poses()->Add(1.f);
  ExpectInvalid(Decode(req), "not a multiple of 12");
  req = PoseRequest(1);
  req.clear_scene_id();
  ExpectInvalid(Decode(req), "scene_id is empty");
  req = PoseRequest(1);
  req.set_threshold(1.5f);
  ExpectInvalid(Decode(req), "threshold");
  req = PoseRequest(1);
  req.mutable_poses()->clear_object_id();
  ExpectInvalid(Decode(req), "poses.object_id is empty");
  // Pose values are checked here, at the edge, and nowhere after it.
  req = PoseRequest(3);
  req.mutable_poses()->set_poses(12 + 10, std::nanf(""));
  ExpectInvalid(Decode(req), "pose 1 has a NaN");
  req = PoseRequest(3);
  req.mutable_poses()->set_poses(24 + 1, 0.3f);  // pose 2 is sheared
  ExpectInvalid(Decode(req), "pose 2: rotation is not orthonormal");
  ServerConfig small;
  small.max_poses_per_request = 2;
  EXPECT_EQ(Decode(PoseRequest(3), small).code(), absl::StatusCode::kResourceExhausted);
  EXPECT_TRUE(Decode(PoseRequest(2), small).ok());
  v1::QueryRequest neither;
  neither.set_scene_id("scene-1");
  ExpectInvalid(Decode(neither), "neither poses nor robot");
}

TEST(ProtoCodec, MalformedAndHugeIdsAreInvalidAndEchoedShort) {
  v1::QueryRequest req = PoseRequest(1);
  req.set_scene_id(std::string(100000, 'a'));
  const absl::Status st = Decode(req);
  ExpectInvalid(st, "scene_id is 100000 bytes");
  EXPECT_LT(st.message().size(), 400u) << st.message().size();
  req = PoseRequest(1);
  req.mutable_poses()->set_object_id("object def\n");
  ExpectInvalid(Decode(req), "poses.object_id");
  EXPECT_TRUE(ValidateId("scene-0123456789abcdef0123456789abcdef", "id").ok());
  EXPECT_EQ(Echo(std::string(1000, 'x')).size(), kMaxEchoBytes + 18);
  EXPECT_EQ(Echo("abc"), "'abc'");
}

TEST(ProtoCodec, FramesAreBoundedAndNamed) {
  std::vector<float> x(12, 0.f);
  x[0] = x[4] = x[8] = 1.f;
  EXPECT_TRUE(ValidateFrame(x.data(), 12, "x_wm").ok());
  ExpectInvalid(ValidateFrame(x.data(), 11, "x_wm"), "x_wm has 11 values");
  x[9] = -1e38f;  // finite, but overflows float in any frame change
  ExpectInvalid(ValidateFrame(x.data(), 12, "robot.x_wb"), "robot.x_wb: translation");
  x[9] = static_cast<float>(kMaxCoordinateM);
  EXPECT_TRUE(ValidateFrame(x.data(), 12, "x_wm").ok());
}

TEST(ProtoCodec, RobotQueryChecksJointsOpeningsAndFrames) {
  RequestInfo info;
  v1::QueryRequest req = RobotRequest(2);
  auto spec = DecodeQuery(req, ServerConfig{}, &info);
  ASSERT_TRUE(spec.ok()) << spec.status();
  EXPECT_TRUE(spec->robot);
  EXPECT_EQ(spec->robot_input.configs.num_configs, 2);
  EXPECT_TRUE(spec->robot_input.configs.self_collision);

  req.mutable_robot()->add_joints(0.0);
  ExpectInvalid(Decode(req), "not a multiple of 7");
  req = RobotRequest(2);
  for (int i = 0; i < 3; ++i) req.mutable_robot()->add_openings(0.02);
  ExpectInvalid(Decode(req), "robot.openings has 3 values");
  req = RobotRequest(1);
  req.mutable_robot()->set_attached_object_id("object-1");
  ExpectInvalid(Decode(req), "needs robot.x_ho");
  req = RobotRequest(1);
  Identity(req.mutable_robot()->mutable_x_ho());
  ExpectInvalid(Decode(req), "without robot.attached_object_id");
  req = RobotRequest(1);
  Identity(req.mutable_robot()->mutable_x_wb(), 3e7f);
  ExpectInvalid(Decode(req), "robot.x_wb");
}

TEST(ProtoCodec, RobotAnswerOverTheMessageLimitIsRefusedAtAdmission) {
  ServerConfig c;
  c.max_message_bytes = 64 << 10;
  v1::QueryRequest req = RobotRequest(2000);
  req.mutable_robot()->set_return_links(true);
  const absl::Status st = Decode(req, c);
  EXPECT_EQ(st.code(), absl::StatusCode::kResourceExhausted) << st;
  EXPECT_NE(std::string(st.message()).find("--max-message-bytes"), std::string::npos) << st;
  req.mutable_robot()->set_return_links(false);
  EXPECT_TRUE(Decode(req, c).ok());
}

TEST(ProtoCodec, ResponseSizeBoundsHoldForRealResponses) {
  for (int links : {0, 11}) {
    RequestInfo info;
    info.robot = true;
    QueryOutput out;
    const int Q = 300;
    out.probabilities.assign(Q, 0.5f);
    out.out_of_volume.assign(Q, 1);
    out.self_collision.assign(Q, 1);
    out.within_limits.assign(Q, 1);
    out.num_links = links;
    out.link_probabilities.assign(Q * links, 0.25f);
    out.link_out_of_volume.assign(Q * links, 1);
    out.queue_seconds = out.compute_seconds = 1e6;
    out.batch_rows = int64_t{1} << 40;
    out.batch_requests = 1 << 30;
    info.request_id = ~uint64_t{0};
    v1::QueryResponse resp;
    EncodeQueryResponse(info, out, &resp);
    EXPECT_LE(static_cast<int64_t>(resp.ByteSizeLong()),
              RobotResponseBytesBound(Q, links, links > 0))
        << links;
  }
}

TEST(ProtoCodec, QueryResponseCarriesFlagsAndThreshold) {
  RequestInfo info;
  info.request_id = 9;
  info.threshold = 0.5f;
  QueryOutput out;
  out.probabilities = {0.9f, 0.1f};
  out.out_of_volume = {0, 1};
  v1::QueryResponse resp;
  EncodeQueryResponse(info, out, &resp);
  EXPECT_EQ(resp.request_id(), 9u);
  ASSERT_EQ(resp.collision_size(), 2);
  EXPECT_TRUE(resp.collision(0));
  EXPECT_FALSE(resp.collision(1));
  EXPECT_TRUE(resp.out_of_volume(1));
  EXPECT_EQ(resp.self_collision_size(), 0);

  EncodeQueryError(4, absl::NotFoundError("gone"), &resp);
  EXPECT_EQ(resp.request_id(), 4u);
  EXPECT_EQ(resp.status_code(), static_cast<int>(absl::StatusCode::kNotFound));
  EXPECT_EQ(resp.probabilities_size(), 0);
}

TEST(ProtoCodec, ParseErrorNamesTheMessage) {
  v1::QueryRequest req;
  const absl::Status st = ParseError(req, "request 2 of the stream");
  ExpectInvalid(st, "request 2 of the stream is not a valid scn.collision.v1.QueryRequest");
}

}  // namespace
}  // namespace scn::service
