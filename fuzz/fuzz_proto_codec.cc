// The service's request decoding (server/proto_codec.h) on arbitrary wire
// bytes: what a client puts on the gRPC port reaches protobuf's parser and
// then DecodeUpload / DecodeQuery, which must refuse anything outside the
// documented shapes and limits with InvalidArgument or ResourceExhausted.
// The first byte picks the message (query, scene upload, object upload);
// the rest is the message's wire bytes.
//
// Checked beyond "no crash": an unparseable message gets InvalidArgument
// naming the message; an accepted query or upload satisfies everything the
// executor relies on without checking again (counts within the limits,
// views inside the message, every pose one the engine accepts, finite
// frames); echoed values in log fields and messages stay bounded.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <type_traits>

#include "core/engine/collision_checker.h"
#include "fuzz/fuzz_input.h"
#include "scn/collision/v1/collision_service.pb.h"
#include "server/config.h"
#include "server/proto_codec.h"

namespace {

namespace v1 = scn::collision::v1;
using scn::fuzz::Check;

// Small limits so that the fuzzer reaches them with small inputs.
const scn::service::ServerConfig& Limits() {
  static const scn::service::ServerConfig config = [] {
    scn::service::ServerConfig c;
    c.max_cloud_points = 64;
    c.max_poses_per_request = 16;
    c.max_configs_per_request = 16;
    c.max_message_bytes = 1 << 16;
    return c;
  }();
  return config;
}

// The view [p, p + n) lies inside the message's own repeated field.
template <typename T>
bool InsideField(const T* p, int64_t n, const google::protobuf::RepeatedField<T>& f) {
  if (n == 0) return true;
  return p >= f.data() && p + n <= f.data() + f.size();
}

void CheckParseError(const google::protobuf::MessageLite& message) {
  const absl::Status st = scn::service::ParseError(message, "fuzz input");
  Check(st.code() == absl::StatusCode::kInvalidArgument, "a parse error that is not InvalidArgument");
  Check(st.message().size() < 512, "a parse error message without bound");
}

void FuzzQuery(const uint8_t* data, size_t size) {
  v1::QueryRequest req;
  if (!req.ParseFromArray(data, static_cast<int>(size))) return CheckParseError(req);
  scn::service::RequestInfo info;
  auto spec = scn::service::DecodeQuery(req, Limits(), &info);
  Check(info.Fields().size() < 2048, "log fields without bound");
  if (!spec.ok()) {
    const auto code = spec.status().code();
    Check(code == absl::StatusCode::kInvalidArgument ||
              code == absl::StatusCode::kResourceExhausted ||
              code == absl::StatusCode::kOutOfRange,
          "a refused query with an unexpected status code");
    Check(spec.status().message().size() < 1024, "a status message without bound");
    return;
  }
  Check(!spec->scene_id.empty(), "an accepted query without a scene");
  if (spec->threshold) Check(std::isfinite(*spec->threshold), "an accepted NaN threshold");
  if (!spec->robot) {
    const auto& p = spec->poses;
    Check(p.n >= 0 && p.n <= Limits().max_poses_per_request, "poses beyond the limit");
    Check(!spec->object_id.empty(), "an accepted pose query without an object");
    Check(InsideField(p.poses_W, 12 * p.n, req.poses().poses()), "poses outside the message");
    // Scored later without a second check: the codec's pass must be the
    // engine's whole contract.
    Check(scn::ValidatePoses(p.poses_W, p.n, p.n).ok(), "accepted poses the engine refuses");
  } else {
    const auto& c = spec->robot_input.configs;
    Check(c.num_configs >= 0 && c.num_configs <= Limits().max_configs_per_request,
          "configurations beyond the limit");
    Check(InsideField(c.joints, 7 * c.num_configs, req.robot().joints()),
          "joints outside the message");
    Check(c.num_openings == 0 || c.num_openings == 1 || c.num_openings == c.num_configs,
          "an opening count that is neither none, one nor one per configuration");
    Check(InsideField(c.openings, c.num_openings, req.robot().openings()),
          "openings outside the message");
    Check(spec->robot_input.X_WB.matrix().allFinite(), "a non-finite base frame");
    Check(c.X_HO.matrix().allFinite(), "a non-finite attached-object frame");
  }
}

template <typename Request>
void FuzzUpload(const uint8_t* data, size_t size) {
  Request req;
  if (!req.ParseFromArray(data, static_cast<int>(size))) return CheckParseError(req);
  auto in = scn::service::DecodeUpload(req);
  if (!in.ok()) {
    Check(in.status().code() == absl::StatusCode::kInvalidArgument,
          "a refused upload that is not InvalidArgument");
    Check(in.status().message().size() < 1024, "a status message without bound");
    return;
  }
  // Shapes and values are the encoding store's to check (EncodingStore::
  // Upload); the codec's contract is a valid checker id and views that stay
  // inside the message.
  Check(in->checker.size() <= scn::service::kMaxIdBytes, "an accepted checker id beyond the limit");
  Check(InsideField(in->points, in->num_values, req.points()), "points outside the message");
  if constexpr (std::is_same_v<Request, v1::UploadSceneRequest>) {
    Check(InsideField(in->x_wm, in->x_wm_size, req.x_wm()), "a frame outside the message");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  switch (data[0] % 3) {
    case 0:
      FuzzQuery(data + 1, size - 1);
      break;
    case 1:
      FuzzUpload<v1::UploadSceneRequest>(data + 1, size - 1);
      break;
    default:
      FuzzUpload<v1::UploadObjectRequest>(data + 1, size - 1);
      break;
  }
  return 0;
}
