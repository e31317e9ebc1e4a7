// C++ client for the collision service (scn.collision.v1) over one
// channel: the CollisionService interface (client/collision_service.h,
// where the frames, layouts, units and errors are written), plus what only
// one channel has: request ids, streams and the health check. No proto or
// gRPC types in this header.
//
// Unary calls are retried on UNAVAILABLE with jittered exponential backoff
// within one overall deadline (every call here is idempotent: ids are
// content hashes). A NOT_FOUND (a restarted server) comes back to the
// caller: ReplicatedClient, even with one target, is the client that
// uploads lost clouds again. Thread-safety: a CollisionClient may be shared
// by threads; a QueryStream takes one writer and one reader thread at a
// time.
#pragma once

#include <chrono>
#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/collision_service.h"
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

class QueryStream;

class CollisionClient : public CollisionService {
 public:
  // Creates the channel (TLS per options); does not wait for a connection.
  static absl::StatusOr<std::unique_ptr<CollisionClient>> Connect(const ClientOptions& options);
  // Uses an existing channel (in-process servers, custom channel arguments).
  CollisionClient(std::shared_ptr<grpc::Channel> channel, const ClientOptions& options);
  ~CollisionClient() override;

  // UploadScene, UploadObject, Release and GetServerInfo: CollisionService's.
  // The queries take a request id as well, echoed in the result (the
  // interface's calls send 0).
  absl::StatusOr<QueryResult> QueryPoses(const std::string& scene_id, const std::string& object_id,
                                         const float* poses_W, int64_t n,
                                         std::optional<float> threshold = std::nullopt,
                                         uint64_t request_id = 0);
  absl::StatusOr<QueryResult> QueryRobot(const std::string& scene_id, const RobotQuery& query,
                                         std::optional<float> threshold = std::nullopt,
                                         uint64_t request_id = 0);
  absl::StatusOr<TrajectoryQueryResult> QueryTrajectories(
      const std::string& scene_id, const TrajectoryRequest& query,
      std::optional<float> threshold = std::nullopt, uint64_t request_id = 0);

  // grpc.health.v1 status name ("SERVING", "NOT_SERVING", ...).
  absl::StatusOr<std::string> Health(const std::string& service = "");

  // A StreamQuery stream, with no deadline unless given.
  absl::StatusOr<std::unique_ptr<QueryStream>> OpenStream(
      std::optional<std::chrono::milliseconds> deadline = std::nullopt);

  // One channel neither re-uploads nor fails over: zeros.
  CollisionServiceStats stats() const override { return {}; }

  const ClientOptions& options() const;
  std::shared_ptr<grpc::Channel> channel() const;

  struct Impl;

 protected:
  absl::StatusOr<UploadResult> DoUploadScene(const float* cloud_W, int64_t n, const Pose* X_WM,
                                             const std::string& checker) override;
  absl::StatusOr<UploadResult> DoUploadObject(const float* cloud_O, int64_t n,
                                              const std::string& checker) override;
  absl::StatusOr<QueryResult> DoQueryPoses(const std::string& scene_id,
                                           const std::string& object_id, const float* poses_W,
                                           int64_t n, std::optional<float> threshold) override;
  absl::StatusOr<QueryResult> DoQueryRobot(const std::string& scene_id, const RobotQuery& query,
                                           std::optional<float> threshold) override;
  absl::StatusOr<TrajectoryQueryResult> DoQueryTrajectories(
      const std::string& scene_id, const TrajectoryRequest& query,
      std::optional<float> threshold) override;
  absl::StatusOr<int> DoRelease(const std::vector<std::string>& ids,
                                std::vector<std::string>* not_found) override;
  absl::StatusOr<ServerInfo> DoGetServerInfo() override;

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
