// The service's edge: proto messages to and from core and server types, and
// every check of a request that needs no server state (shapes, counts,
// limits, frames, ids). Pure functions, testable without a server; the only
// file besides the reactors that knows the proto.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "absl/status/statusor.h"
#include "server/config.h"
#include "server/encoding_cache.h"
#include "server/encoding_store.h"
#include "server/query_job.h"

namespace google::protobuf {
class MessageLite;
}

namespace scn::collision::v1 {
class QueryRequest;
class QueryResponse;
class ServerInfo;
class UploadObjectRequest;
class UploadResponse;
class UploadSceneRequest;
}  // namespace scn::collision::v1

namespace scn::service {

namespace v1 = ::scn::collision::v1;

// Longest echoed value (an id, a checker name) in a status message or a
// log line; longer ones are cut and their length given.
inline constexpr size_t kMaxEchoBytes = 80;
// Longest well-formed id or checker name.
inline constexpr size_t kMaxIdBytes = 128;
// Coordinates and translations beyond this (metres) are refused at the edge
// so no frame change can overflow float.
inline constexpr double kMaxCoordinateM = 1e6;

// Seconds as whole microseconds (Timing fields, log lines).
int64_t Micros(double seconds);

// `value` quoted for a message, cut to kMaxEchoBytes.
std::string Echo(absl::string_view value);

// InvalidArgument unless `id` is 1..kMaxIdBytes of [A-Za-z0-9._:-].
// `field` names it in the message.
absl::Status ValidateId(absl::string_view id, const char* field);

// A 12-value pose (R row-major, then t): rotation orthonormal, every value
// finite, |t| within kMaxCoordinateM. `field` names it.
absl::Status ValidateFrame(const float* values, int size, const char* field);

// Per-request facts for the log line and the response.
struct RequestInfo {
  uint64_t request_id = 0;
  bool robot = false;
  bool trajectory = false;
  std::string scene_id;
  std::string object_id;
  int64_t n = 0;  // poses, configurations or (trajectories) interpolated checks
  int64_t rollouts = 0;  // trajectories
  float threshold = 0.5f;

  std::string Fields() const;
  const char* Kind() const;  // "poses", "robot" or "trajectory" (metric labels)
};

// Request decoding. The decoded views point into the proto message, which
// must outlive them.
absl::StatusOr<UploadInput> DecodeUpload(const v1::UploadSceneRequest& req);
absl::StatusOr<UploadInput> DecodeUpload(const v1::UploadObjectRequest& req);

// Checks everything about `req` that needs no cache (ids, counts against
// the limits in `config`, threshold, frames) and fills `info` as far as it
// got. Pose values are validated here (ValidatePoses, in W), once: the
// executor scores them without a second pass. Joints and openings are
// validated by the engine's RobotCollisionChecker::ValidateQuery.
absl::StatusOr<QuerySpec> DecodeQuery(const v1::QueryRequest& req, const ServerConfig& config,
                                      RequestInfo* info);

// Response encoding.
void EncodeUploadResponse(const UploadResult& result, v1::UploadResponse* out);
void EncodeQueryResponse(const RequestInfo& info, const QueryOutput& out, v1::QueryResponse* resp);
// A streamed request that failed: its id and status, nothing else.
void EncodeQueryError(uint64_t request_id, const absl::Status& st, v1::QueryResponse* resp);

// Everything GetServerInfo reports.
struct ServerFacts {
  const ServerConfig* config = nullptr;
  const std::map<std::string, std::shared_ptr<const LoadedChecker>>* checkers = nullptr;
  CacheStats cache;
  std::string grpc_version;
  bool tls = false;
  double uptime_seconds = 0;
};
void EncodeServerInfo(const ServerFacts& facts, v1::ServerInfo* info);

// Bytes on the wire that do not parse as `message`: InvalidArgument naming
// the message type, `what` says which (e.g. "request 3 of the stream").
absl::Status ParseError(const google::protobuf::MessageLite& message, absl::string_view what);

// Wire bytes for a robot answer of `configs` configurations (with
// `links` per configuration when the links are returned): an upper bound,
// for refusing an answer larger than --max-message-bytes before the work.
int64_t RobotResponseBytesBound(int64_t configs, int links, bool return_links);
int64_t PoseResponseBytesBound(int64_t poses);
// A trajectory answer of `rollouts` rollouts and `steps` step probabilities.
int64_t TrajectoryResponseBytesBound(int64_t rollouts, int64_t steps);

}  // namespace scn::service
