#include "server/proto_codec.h"

#include <cmath>
#include <cstring>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "core/robot/panda_model.h"
#include "google/protobuf/stubs/common.h"
#include "scn/collision/v1/collision_service.pb.h"

#ifndef SCN_VERSION
#define SCN_VERSION "0.0.0"
#endif

namespace scn::service {
namespace {

bool IdChar(char c) {
  return (c >= 'a' && c <= 'z') || (c >= 'A' && c <= 'Z') || (c >= '0' && c <= '9') || c == '-' ||
         c == '_' || c == '.' || c == ':';
}

// Wire size of a packed repeated field of `count` elements of `bytes` each.
int64_t PackedBytes(int64_t count, int bytes) {
  return count == 0 ? 0 : 1 + 10 + count * bytes;
}

absl::StatusOr<QuerySpec> DecodePoses(const v1::PoseQuery& q, const ServerConfig& config,
                                      RequestInfo* info, QuerySpec spec) {
  info->object_id = q.object_id();
  if (q.object_id().empty()) return absl::InvalidArgumentError("poses.object_id is empty");
  SCN_RETURN_IF_ERROR(ValidateId(q.object_id(), "poses.object_id"));
  if (q.poses_size() % 12 != 0)
    return absl::InvalidArgumentError(absl::StrFormat(
        "poses has %d values, not a multiple of 12 (R row-major, then t, per pose)",
        q.poses_size()));
  const int64_t n = q.poses_size() / 12;
  info->n = n;
  if (n > config.max_poses_per_request)
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%d poses in one request; the limit is %d (--max-poses-per-request): split it", n,
        config.max_poses_per_request));
  // The one check of the pose values on the query path: the executor scores
  // them without a second pass (CollisionChecker::ScoreValidatedPoses).
  SCN_RETURN_IF_ERROR(ValidatePoses(q.poses().data(), n, n));
  spec.object_id = q.object_id();
  spec.poses = PoseInput{q.poses().data(), n};
  return spec;
}

// The base pose and the held object of a robot or trajectory query (both
// messages name these fields alike); `prefix` names the message in errors.
template <typename Message>
absl::Status DecodeBaseAndHeld(const Message& q, const char* prefix, Pose* X_WB, Pose* X_HO,
                               std::string* object_id) {
  const std::string p(prefix);
  if (q.x_wb_size() != 0) {
    SCN_RETURN_IF_ERROR(ValidateFrame(q.x_wb().data(), q.x_wb_size(), (p + ".x_wb").c_str()));
    *X_WB = PoseFromRow12(q.x_wb().data());
  }
  if (!q.attached_object_id().empty()) {
    SCN_RETURN_IF_ERROR(
        ValidateId(q.attached_object_id(), (p + ".attached_object_id").c_str()));
    if (q.x_ho_size() == 0)
      return absl::InvalidArgumentError(
          absl::StrCat(p, ".attached_object_id needs ", p, ".x_ho, the object's pose in the hand"));
    SCN_RETURN_IF_ERROR(ValidateFrame(q.x_ho().data(), q.x_ho_size(), (p + ".x_ho").c_str()));
    *X_HO = PoseFromRow12(q.x_ho().data());
    *object_id = q.attached_object_id();
  } else if (q.x_ho_size() != 0) {
    return absl::InvalidArgumentError(
        absl::StrCat(p, ".x_ho given without ", p, ".attached_object_id"));
  }
  return absl::OkStatus();
}

absl::StatusOr<QuerySpec> DecodeRobot(const v1::RobotQuery& q, const ServerConfig& config,
                                      RequestInfo* info, QuerySpec spec) {
  info->object_id = q.attached_object_id();
  spec.robot = true;
  if (q.joints_size() % panda::kNumJoints != 0)
    return absl::InvalidArgumentError(
        absl::StrFormat("robot.joints has %d values, not a multiple of 7", q.joints_size()));
  const int64_t Q = q.joints_size() / panda::kNumJoints;
  info->n = Q;
  if (Q > config.max_configs_per_request)
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%d configurations in one request; the limit is %d (--max-configs-per-request)", Q,
        config.max_configs_per_request));
  if (q.openings_size() > 1 && q.openings_size() != Q)
    return absl::InvalidArgumentError(absl::StrFormat(
        "robot.openings has %d values; give none, one, or one per configuration (%d)",
        q.openings_size(), Q));
  RobotInput& in = spec.robot_input;
  RobotConfigurations& c = in.configs;
  c.joints = q.joints().data();
  c.num_configs = Q;
  c.openings = q.openings().data();
  c.num_openings = q.openings_size();
  c.self_collision = !q.skip_self_collision();
  c.return_links = q.return_links();
  SCN_RETURN_IF_ERROR(DecodeBaseAndHeld(q, "robot", &in.X_WB, &c.X_HO, &spec.object_id));
  const int links = panda::kNumLearnedLinks + (spec.object_id.empty() ? 0 : 1);
  const int64_t bound = RobotResponseBytesBound(Q, links, c.return_links);
  if (bound > config.max_message_bytes)
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the answer to %d configurations%s could reach %d bytes, over this server's "
        "--max-message-bytes %d: split the request",
        Q, c.return_links ? " with return_links" : "", bound, config.max_message_bytes));
  return spec;
}

absl::StatusOr<QuerySpec> DecodeTrajectory(const v1::TrajectoryQuery& q,
                                           const ServerConfig& config, RequestInfo* info,
                                           QuerySpec spec) {
  info->object_id = q.attached_object_id();
  spec.trajectory = true;
  const int64_t R = q.waypoint_counts_size();
  info->rollouts = R;
  if (q.checks_per_segment() < 1)
    return absl::InvalidArgumentError(absl::StrFormat(
        "trajectory.checks_per_segment is %d; give at least 1", q.checks_per_segment()));
  // Rows and checks in int64 from int32 counts: no overflow for any message.
  int64_t rows = 0, checks = 0;
  for (int64_t r = 0; r < R; ++r) {
    const int32_t w = q.waypoint_counts(static_cast<int>(r));
    if (w < 0)
      return absl::InvalidArgumentError(
          absl::StrFormat("trajectory.waypoint_counts[%d] is %d; counts are >= 0", r, w));
    rows += 1 + w;
    checks += static_cast<int64_t>(w) * q.checks_per_segment();
  }
  info->n = checks;
  if (q.joints_size() != rows * panda::kNumJoints)
    return absl::InvalidArgumentError(absl::StrFormat(
        "trajectory.joints has %d values; %d rollouts with %d waypoints after their starts "
        "need %d (7 per row)",
        q.joints_size(), R, rows - R, rows * panda::kNumJoints));
  if (rows > config.max_configs_per_request)
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%d trajectory rows (starts and waypoints) in one request; the limit is %d "
        "(--max-configs-per-request)",
        rows, config.max_configs_per_request));
  if (checks > config.max_checks_per_request)
    return absl::ResourceExhaustedError(absl::StrFormat(
        "%d interpolated checks in one request; the limit is %d (--max-checks-per-request): "
        "split the rollouts",
        checks, config.max_checks_per_request));
  TrajectoryInput& in = spec.trajectory_input;
  RobotTrajectories& t = in.rollouts;
  // Views into the request: the engine interpolates from these in place.
  t.joints = q.joints().data();
  t.waypoint_counts = q.waypoint_counts().data();
  t.num_rollouts = R;
  t.checks_per_segment = q.checks_per_segment();
  if (q.has_opening()) t.opening = q.opening();
  t.self_collision = !q.skip_self_collision();
  t.return_step_probabilities = q.return_step_probabilities();
  SCN_RETURN_IF_ERROR(DecodeBaseAndHeld(q, "trajectory", &in.X_WB, &t.X_HO, &spec.object_id));
  const int64_t bound = TrajectoryResponseBytesBound(R, t.return_step_probabilities ? checks : 0);
  if (bound > config.max_message_bytes)
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the answer to %d rollouts%s could reach %d bytes, over this server's "
        "--max-message-bytes %d: split the request",
        R, t.return_step_probabilities ? " with step probabilities" : "", bound,
        config.max_message_bytes));
  // Joint values, the opening and the threshold: the engine's
  // ValidateTrajectories, on the worker, as for robot queries.
  return spec;
}

}  // namespace

int64_t Micros(double seconds) { return static_cast<int64_t>(std::llround(seconds * 1e6)); }

std::string Echo(absl::string_view value) {
  if (value.size() <= kMaxEchoBytes) return absl::StrCat("'", value, "'");
  return absl::StrCat("'", value.substr(0, kMaxEchoBytes), "...' (", value.size(), " bytes)");
}

absl::Status ValidateId(absl::string_view id, const char* field) {
  if (id.size() > kMaxIdBytes)
    return absl::InvalidArgumentError(absl::StrFormat(
        "%s is %d bytes; ids are at most %d: %s", field, id.size(), kMaxIdBytes, Echo(id)));
  for (char c : id)
    if (!IdChar(c))
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s %s has a character outside [A-Za-z0-9._:-]", field, Echo(id)));
  return absl::OkStatus();
}

absl::Status ValidateFrame(const float* values, int size, const char* field) {
  if (size != 12)
    return absl::InvalidArgumentError(
        absl::StrFormat("%s has %d values; a pose is 12 (R row-major, then t)", field, size));
  absl::Status st = ValidatePoses(values, 1, 1);
  if (!st.ok()) return absl::InvalidArgumentError(absl::StrCat(field, ": ", st.message()));
  for (int k = 9; k < 12; ++k)
    if (std::abs(values[k]) > kMaxCoordinateM)
      return absl::InvalidArgumentError(absl::StrFormat(
          "%s: translation %g m is beyond +-%g m", field, values[k], kMaxCoordinateM));
  return absl::OkStatus();
}

std::string RequestInfo::Fields() const {
  std::string fields = absl::StrFormat("req=%d kind=%s scene=%s object=%s n=%d", request_id,
                                       Kind(), scene_id.empty() ? "-" : Echo(scene_id),
                                       object_id.empty() ? "-" : Echo(object_id), n);
  if (trajectory) absl::StrAppend(&fields, " rollouts=", rollouts);
  return fields;
}

const char* RequestInfo::Kind() const {
  return trajectory ? "trajectory" : robot ? "robot" : "poses";
}

namespace {

template <typename Request>
absl::StatusOr<UploadInput> DecodeUploadRequest(const Request& req) {
  if (!req.checker().empty()) SCN_RETURN_IF_ERROR(ValidateId(req.checker(), "checker"));
  UploadInput in;
  in.is_scene = std::is_same_v<Request, v1::UploadSceneRequest>;
  in.checker = req.checker();
  in.points = req.points().data();
  in.num_values = req.points_size();
  if constexpr (std::is_same_v<Request, v1::UploadSceneRequest>) {
    in.x_wm = req.x_wm().data();
    in.x_wm_size = req.x_wm_size();
  }
  return in;
}

}  // namespace

absl::StatusOr<UploadInput> DecodeUpload(const v1::UploadSceneRequest& req) {
  return DecodeUploadRequest(req);
}

absl::StatusOr<UploadInput> DecodeUpload(const v1::UploadObjectRequest& req) {
  return DecodeUploadRequest(req);
}

absl::StatusOr<QuerySpec> DecodeQuery(const v1::QueryRequest& req, const ServerConfig& config,
                                      RequestInfo* info) {
  info->request_id = req.request_id();
  info->scene_id = req.scene_id();
  info->robot = req.query_case() == v1::QueryRequest::kRobot;
  info->trajectory = req.query_case() == v1::QueryRequest::kTrajectory;
  if (req.scene_id().empty()) return absl::InvalidArgumentError("scene_id is empty");
  SCN_RETURN_IF_ERROR(ValidateId(req.scene_id(), "scene_id"));
  QuerySpec spec;
  spec.scene_id = req.scene_id();
  if (req.has_threshold()) {
    if (!std::isfinite(req.threshold()) || req.threshold() < 0.f || req.threshold() > 1.f)
      return absl::InvalidArgumentError(
          absl::StrFormat("threshold %g is not in [0, 1]", req.threshold()));
    spec.threshold = req.threshold();
    info->threshold = req.threshold();
  }
  switch (req.query_case()) {
    case v1::QueryRequest::kPoses:
      return DecodePoses(req.poses(), config, info, std::move(spec));
    case v1::QueryRequest::kRobot:
      return DecodeRobot(req.robot(), config, info, std::move(spec));
    case v1::QueryRequest::kTrajectory:
      return DecodeTrajectory(req.trajectory(), config, info, std::move(spec));
    case v1::QueryRequest::QUERY_NOT_SET:
      break;
  }
  return absl::InvalidArgumentError("the request sets neither poses nor robot nor trajectory");
}

void EncodeUploadResponse(const UploadResult& result, v1::UploadResponse* out) {
  const CacheEntry& entry = *result.entry;
  out->set_id(result.id);
  out->set_cache_hit(result.cache_hit);
  v1::EncodingInfo* info = out->mutable_info();
  info->set_checker(entry.checker);
  info->set_bytes(static_cast<int64_t>(entry.bytes));
  if (entry.kind == CacheEntry::Kind::kScene) {
    info->set_points_in(entry.scene->points_in);
    info->set_points_kept(entry.scene->points_kept);
    info->set_points_outside(entry.scene->points_outside);
    info->set_encode_seconds(entry.scene->encode_seconds);
  } else {
    info->set_points_in(entry.object->points_in);
    info->set_points_kept(entry.object->points_in);
    info->set_encode_seconds(entry.object->encode_seconds);
    for (int k = 0; k < 3; ++k)
      info->add_centroid_o(static_cast<float>(entry.object->centroid_O[k]));
  }
}

void EncodeQueryResponse(const RequestInfo& info, const QueryOutput& out,
                         v1::QueryResponse* resp) {
  resp->set_request_id(info.request_id);
  resp->set_threshold(info.threshold);
  if (info.trajectory) {
    // Packed fields copied as blocks: a few bytes per rollout.
    const TrajectoryResult& t = out.trajectory;
    v1::TrajectoryAnswer* a = resp->mutable_trajectory();
    const int R = static_cast<int>(t.first_collision.size());
    a->mutable_first_collision()->Resize(R, -1);
    if (R > 0)
      std::memcpy(a->mutable_first_collision()->mutable_data(), t.first_collision.data(),
                  sizeof(int32_t) * R);
    a->mutable_cause()->Reserve(R);
    for (uint8_t c : t.cause) a->add_cause(c);
    a->mutable_max_probability()->Resize(R, 0.f);
    if (R > 0)
      std::memcpy(a->mutable_max_probability()->mutable_data(), t.max_probability.data(),
                  sizeof(float) * R);
    const int S = static_cast<int>(t.step_probabilities.size());
    a->mutable_step_probabilities()->Resize(S, 0.f);
    if (S > 0)
      std::memcpy(a->mutable_step_probabilities()->mutable_data(), t.step_probabilities.data(),
                  sizeof(float) * S);
    a->set_checks_scored(t.checks_scored);
  }
  const int64_t n = static_cast<int64_t>(out.probabilities.size());
  auto* p = resp->mutable_probabilities();
  p->Resize(static_cast<int>(n), 0.f);
  if (n > 0) std::memcpy(p->mutable_data(), out.probabilities.data(), sizeof(float) * n);
  auto* coll = resp->mutable_collision();
  auto* oov = resp->mutable_out_of_volume();
  coll->Resize(static_cast<int>(n), false);
  oov->Resize(static_cast<int>(n), false);
  for (int64_t i = 0; i < n; ++i) {
    bool c = out.probabilities[i] > info.threshold;
    if (info.robot) c = c || out.self_collision[i];
    coll->Set(static_cast<int>(i), c);
    oov->Set(static_cast<int>(i), out.out_of_volume[i] != 0);
  }
  if (info.robot) {
    for (int64_t i = 0; i < n; ++i) {
      resp->add_self_collision(out.self_collision[i] != 0);
      resp->add_within_limits(out.within_limits[i] != 0);
    }
    if (out.num_links > 0) {
      resp->set_num_links(out.num_links);
      resp->mutable_link_probabilities()->Add(out.link_probabilities.begin(),
                                              out.link_probabilities.end());
      for (uint8_t f : out.link_out_of_volume) resp->add_link_out_of_volume(f != 0);
    }
  }
  v1::Timing* t = resp->mutable_timing();
  t->set_queue_us(Micros(out.queue_seconds));
  t->set_compute_us(Micros(out.compute_seconds));
  t->set_batch_rows(out.batch_rows);
  t->set_batch_requests(out.batch_requests);
  t->set_kinematics_us(Micros(out.kinematics_seconds));
  t->set_scoring_us(Micros(out.scoring_seconds));
}

void EncodeQueryError(uint64_t request_id, const absl::Status& st, v1::QueryResponse* resp) {
  resp->Clear();
  resp->set_request_id(request_id);
  resp->set_status_code(static_cast<int>(st.code()));
  resp->set_status_message(std::string(st.message()));
}

void EncodeServerInfo(const ServerFacts& facts, v1::ServerInfo* info) {
  const ServerConfig& config = *facts.config;
  info->set_server_version(SCN_VERSION);
  info->set_api_version("scn.collision.v1");
  info->set_grpc_version(facts.grpc_version);
  info->set_protobuf_version(google::protobuf::internal::VersionString(GOOGLE_PROTOBUF_VERSION));
  info->set_default_checker(config.default_checker);
  for (const auto& [name, c] : *facts.checkers) {
    v1::CheckerInfo* ci = info->add_checkers();
    ci->set_name(name);
    ci->set_description(c->description);
    ci->set_exact(c->caps.exact);
    ci->set_probabilistic(c->caps.probabilistic);
    ci->set_default_threshold(static_cast<float>(c->caps.default_threshold));
    for (int k = 0; k < 3; ++k) {
      ci->add_volume_min_m(static_cast<float>(c->caps.volume_M.min[k]));
      ci->add_volume_max_m(static_cast<float>(c->caps.volume_M.max[k]));
    }
    for (const auto& [k, v] : c->metadata) (*ci->mutable_metadata())[k] = v;
    ci->set_robot_queries(c->robot != nullptr);
  }
  v1::Limits* l = info->mutable_limits();
  l->set_max_cloud_points(config.max_cloud_points);
  l->set_max_poses_per_request(config.max_poses_per_request);
  l->set_max_configs_per_request(config.max_configs_per_request);
  l->set_max_message_bytes(config.max_message_bytes);
  l->set_max_batch_poses(config.max_batch_poses);
  l->set_max_batch_delay_us(config.max_batch_delay_us);
  l->set_max_queued_requests(config.max_queued_requests);
  l->set_max_queued_poses(config.max_queued_poses);
  l->set_max_inflight_per_stream(config.max_inflight_per_stream);
  l->set_max_checks_per_request(config.max_checks_per_request);
  const CacheStats& s = facts.cache;
  v1::CacheStats* cs = info->mutable_cache();
  cs->set_entries(s.entries);
  cs->set_bytes(s.bytes);
  cs->set_budget_bytes(s.budget_bytes);
  cs->set_hits(s.hits);
  cs->set_misses(s.misses);
  cs->set_evictions(s.evictions);
  cs->set_releases(s.releases);
  v1::RobotInfo* r = info->mutable_robot();
  r->set_model("franka-panda");
  for (const auto& n : RobotCollisionChecker::LinkNames()) r->add_links(n);
  r->set_points_per_link(config.robot ? config.robot_points_per_link : 0);
  info->set_auth_required(!config.auth_token.empty());
  info->set_tls(facts.tls);
  info->set_uptime_seconds(facts.uptime_seconds);
  info->set_replica_name(config.replica_name);
}

absl::Status ParseError(const google::protobuf::MessageLite& message, absl::string_view what) {
  return absl::InvalidArgumentError(absl::StrCat(
      what, " is not a valid ", message.GetTypeName(),
      " (truncated or wrong field types, or a string that is not UTF-8)"));
}

int64_t PoseResponseBytesBound(int64_t poses) {
  return 128 + PackedBytes(poses, 4) + 2 * PackedBytes(poses, 1);
}

int64_t TrajectoryResponseBytesBound(int64_t rollouts, int64_t steps) {
  return 128 + PackedBytes(rollouts, 10) + 2 * PackedBytes(rollouts, 4) + PackedBytes(steps, 4);
}

int64_t RobotResponseBytesBound(int64_t configs, int links, bool return_links) {
  int64_t b = 128 + PackedBytes(configs, 4) + 4 * PackedBytes(configs, 1);
  if (return_links) b += PackedBytes(configs * links, 4) + PackedBytes(configs * links, 1);
  return b;
}

}  // namespace scn::service
