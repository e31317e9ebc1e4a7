// C++ client for the collision service (scn.collision.v1). No proto or gRPC
// types in this header: clouds and poses go in as packed float arrays, the
// layouts of core/engine/collision_checker.h.
//
// Frames: W is the caller's world frame. A scene uploaded with X_WM (the
// pose of the checker's scene volume in W) takes query poses X_WO in W;
// without it W is the model frame M. Object clouds are in the object's own
// frame O. Robot configurations put the Panda base at X_WB (identity: W is
// the base frame).
//
// Errors come back as absl::Status with the server's code and message.
// Unary calls are retried on UNAVAILABLE with jittered exponential backoff
// within one overall deadline (every call here is idempotent: ids are
// content hashes). Thread-safety: a CollisionClient may be shared by
// threads; a QueryStream takes one writer and one reader thread at a time.
#pragma once

#include <chrono>
#include <cstdint>
#include <map>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/engine/robot_query.h"
#include "core/geometry/types.h"

namespace grpc {
class Channel;
}

namespace scn::client {

struct ClientOptions {
  std::string target = "localhost:50051";
  std::string auth_token;  // sent as "authorization: Bearer <token>"
  // Sent as "x-scn-route-key" on every call: an L7 load balancer hashing on
  // it keeps one planner's uploads and queries on one replica, whose cache
  // then stays warm (see deploy/README.md). Empty: not sent.
  std::string route_key;
  bool tls = false;
  std::string tls_ca_file;      // PEM roots; empty: the system's
  std::string tls_server_name;  // override the name checked against the certificate
  std::string tls_cert_file;    // client certificate (mutual TLS)
  std::string tls_key_file;
  std::chrono::milliseconds deadline{30000};  // per call, all attempts together
  int max_attempts = 4;
  std::chrono::milliseconds initial_backoff{50};
  std::chrono::milliseconds max_backoff{2000};
  double backoff_multiplier = 2.0;
  // How long one connection attempt may take before it is abandoned.
  std::chrono::milliseconds connect_timeout{20000};
  // Clouds with more points are uploaded in client-streamed chunks of this
  // many points.
  int64_t stream_chunk_points = 65536;
};

struct UploadResult {
  std::string id;
  bool cache_hit = false;
  std::string checker;
  int64_t points_in = 0;
  int64_t points_kept = 0;
  int64_t points_outside = 0;
  double encode_seconds = 0;
  int64_t bytes = 0;
  Vec3 centroid_O = Vec3::Zero();  // objects
};

struct QueryTiming {
  int64_t queue_us = 0;
  int64_t compute_us = 0;
  int64_t batch_rows = 0;
  int batch_requests = 0;
};

// One response: the engine's scores (core/engine/robot_query.h; pose
// queries: n probabilities and out_of_volume flags; robot queries: Q values,
// plus Q x num_links link values when asked for) and what the service adds.
struct QueryResult : RobotResult {
  absl::Status status;  // streams: this request's status
  uint64_t request_id = 0;
  std::vector<uint8_t> collision;  // probability above the threshold (robot: or self-collision)
  float threshold = 0;
  QueryTiming timing;
};

// A robot query as the client sends it. It owns its arrays (a stream or a
// retry on another replica sends them again) and sends them as given, so the
// server's checks of their counts hold for every client; the server decodes
// it into the engine's RobotConfigurations (core/engine/robot_query.h).
struct RobotQuery {
  std::vector<double> joints;    // Q x 7, radians
  std::vector<double> openings;  // none (fully open), one, or Q; metres
  std::optional<Pose> X_WB;      // robot base in W; none: identity
  std::string attached_object_id;
  Pose X_HO = Pose::Identity();  // attached object in the hand frame
  bool self_collision = true;
  bool return_links = false;
};

struct CheckerSummary {
  std::string name;
  std::string description;
  bool exact = false;
  bool probabilistic = false;
  float default_threshold = 0.5f;
  bool robot_queries = false;
  std::map<std::string, std::string> metadata;
};

struct ServerInfo {
  std::string server_version, api_version, grpc_version, protobuf_version;
  std::string default_checker;
  std::vector<CheckerSummary> checkers;
  int64_t max_cloud_points = 0, max_poses_per_request = 0, max_configs_per_request = 0;
  int64_t max_message_bytes = 0, max_batch_poses = 0, max_batch_delay_us = 0;
  int64_t cache_entries = 0, cache_bytes = 0, cache_budget_bytes = 0;
  int64_t cache_hits = 0, cache_misses = 0, cache_evictions = 0;
  bool auth_required = false, tls = false;
  double uptime_seconds = 0;
  std::string replica_name;  // the server's --replica-name
};

class QueryStream;

class CollisionClient {
 public:
  // Creates the channel (TLS per options); does not wait for a connection.
  static absl::StatusOr<std::unique_ptr<CollisionClient>> Connect(const ClientOptions& options);
  // Uses an existing channel (in-process servers, custom channel arguments).
  CollisionClient(std::shared_ptr<grpc::Channel> channel, const ClientOptions& options);
  ~CollisionClient();

  // cloud_W: n x 3. X_WM: the scene volume's pose in W, or null for W = M.
  // An empty checker means the server's default.
  absl::StatusOr<UploadResult> UploadScene(const float* cloud_W, int64_t n,
                                           const Pose* X_WM = nullptr,
                                           const std::string& checker = "");
  absl::StatusOr<UploadResult> UploadObject(const float* cloud_O, int64_t n,
                                            const std::string& checker = "");

  // poses_W: n x 12 poses X_WO.
  absl::StatusOr<QueryResult> QueryPoses(const std::string& scene_id, const std::string& object_id,
                                         const float* poses_W, int64_t n,
                                         std::optional<float> threshold = std::nullopt,
                                         uint64_t request_id = 0);
  absl::StatusOr<QueryResult> QueryRobot(const std::string& scene_id, const RobotQuery& query,
                                         std::optional<float> threshold = std::nullopt,
                                         uint64_t request_id = 0);

  // Number released; ids that were not cached go to `not_found`.
  absl::StatusOr<int> Release(const std::vector<std::string>& ids,
                              std::vector<std::string>* not_found = nullptr);
  absl::StatusOr<ServerInfo> GetServerInfo();
  // grpc.health.v1 status name ("SERVING", "NOT_SERVING", ...).
  absl::StatusOr<std::string> Health(const std::string& service = "");

  // A StreamQuery stream, with no deadline unless given.
  absl::StatusOr<std::unique_ptr<QueryStream>> OpenStream(
      std::optional<std::chrono::milliseconds> deadline = std::nullopt);

  const ClientOptions& options() const;
  std::shared_ptr<grpc::Channel> channel() const;

  struct Impl;

 private:
  std::unique_ptr<Impl> impl_;
};

class QueryStream {
 public:
  ~QueryStream();  // cancels a stream that was not finished
  // False once the stream is broken (Finish tells why).
  bool SendPoses(uint64_t request_id, const std::string& scene_id, const std::string& object_id,
                 const float* poses_W, int64_t n, std::optional<float> threshold = std::nullopt);
  bool SendRobot(uint64_t request_id, const std::string& scene_id, const RobotQuery& query,
                 std::optional<float> threshold = std::nullopt);
  // Blocks for the next response; false when the stream has ended.
  bool Read(QueryResult* result);
  // No more requests; responses keep coming until Read returns false.
  bool WritesDone();
  // The stream's final status, after Read returned false.
  absl::Status Finish();
  void Cancel();

  struct Impl;
  explicit QueryStream(std::unique_ptr<Impl> impl);

 private:
  std::unique_ptr<Impl> impl_;
};

// Creates a channel per options (used by the client and the load tester).
absl::StatusOr<std::shared_ptr<grpc::Channel>> MakeChannel(const ClientOptions& options,
                                                           int channel_index = 0);

}  // namespace scn::client
