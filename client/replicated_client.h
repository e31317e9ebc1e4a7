// A collision-service client for several replicas that keeps one route
// key's scenes on one replica and survives that replica going away.
//
// Two ways to reach the replicas:
//  - through an L7 balancer (deploy/nginx): `replicas` empty, one channel to
//    client.target; the balancer hashes the x-scn-route-key header;
//  - without one: `replicas` lists every replica (or ResolveReplicas turns a
//    DNS name with several addresses, e.g. a Kubernetes headless Service,
//    into that list); the client keeps one channel per replica and picks one
//    by a consistent-hash ring on the route key (client/hash_ring.h). A
//    replica that answers UNAVAILABLE (after CollisionClient's own retries)
//    or CANCELLED (a call it had accepted when it shut down) is skipped for
//    `replica_down_for`, and the key moves to the next replica on the ring;
//    through a balancer such a call is sent again (twice at most).
//
// Either way a key that moved finds a replica without its scenes: queries
// answer NOT_FOUND. The client keeps a copy of every cloud it uploaded (or
// calls `reupload` for ids it does not hold), uploads again to the
// replica now serving the key, logs one warning and repeats the query; ids
// are content hashes, so the re-upload returns the same id and the caller
// sees only the right answer.
//
// One server is the same class with one target: `replicas` empty and
// client.target the server. A restart is then ridden out as the planner
// needs: CollisionClient retries UNAVAILABLE (max_attempts, with backoff,
// within the deadline) while the server is down, a call that still finds it
// gone (UNAVAILABLE, or CANCELLED from its shutdown) is sent again twice
// more after initial_backoff, and the NOT_FOUND the restarted server
// answers is met by uploading the held clouds again.
//
// The CollisionService interface (client/collision_service.h: frames,
// layouts, units, errors); thread-safe: calls may come from any threads.
#pragma once

#include <chrono>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "client/collision_client.h"
#include "client/collision_service.h"

namespace scn::client {

class ReplicatedClient;

struct ReplicatedClientOptions {
  // Per-channel settings; client.route_key is the key every call routes by.
  // With `replicas` empty, client.target is the balancer (or the one server).
  ClientOptions client;
  // host:port of every replica: client-side ring instead of a balancer.
  std::vector<std::string> replicas;
  int ring_points_per_replica = 160;
  // How long a replica that answered UNAVAILABLE is left out of the ring.
  std::chrono::milliseconds replica_down_for{5000};
  // Re-uploads per call before NOT_FOUND reaches the caller.
  int max_reuploads = 2;
  // Keep a copy of each uploaded cloud for re-uploads (memory: 12 bytes a
  // point). False: only `reupload` can restore a lost id.
  bool keep_clouds = true;
  // Called for an id the client holds no cloud for; it should upload that
  // id again through `client` (returning the upload's status).
  std::function<absl::Status(const std::string& id, ReplicatedClient& client)> reupload;
};

// "host:port" -> one "address:port" per address the name resolves to
// (IPv6 in brackets), sorted and deduplicated; NotFound if it resolves to
// nothing, InvalidArgument without a port.
absl::StatusOr<std::vector<std::string>> ResolveReplicas(const std::string& host_port);

// One request of a streamed batch (ReplicatedClient::QueryBatch): a pose
// query (object_id and n x 12 poses_W) or, with `robot`, a robot query.
// The request owns its arrays: a failover sends it again.
struct StreamRequest {
  uint64_t request_id = 0;  // unique within the batch
  std::string scene_id;
  bool robot = false;
  std::string object_id;       // pose queries
  std::vector<float> poses_W;  // pose queries: n x 12
  RobotQuery robot_query;      // robot queries
  std::optional<float> threshold;
};

class ReplicatedClient : public CollisionService {
 public:
  // One channel per target (options.replicas, or client.target alone);
  // does not wait for connections. InvalidArgument for a replica listed
  // twice.
  static absl::StatusOr<std::unique_ptr<ReplicatedClient>> Create(
      const ReplicatedClientOptions& options);
  // Over existing channels (in-process servers, custom channel arguments):
  // channels[i] reaches the i-th target, in the order above.
  static absl::StatusOr<std::unique_ptr<ReplicatedClient>> Create(
      const ReplicatedClientOptions& options,
      const std::vector<std::shared_ptr<grpc::Channel>>& channels);
  ~ReplicatedClient() override;

  // UploadScene, UploadObject, QueryPoses, QueryRobot, QueryTrajectories,
  // Release and
  // GetServerInfo: CollisionService's, on the replica serving the key. An
  // uploaded cloud is held under its id (keep_clouds) until Release or
  // Forget; queries answered NOT_FOUND upload their ids again and repeat.

  // Streams `requests` over one StreamQuery call on the key's replica and
  // returns one result per request, in the order given (each result's
  // `status` is that request's). Failover as for the unary calls, per
  // request: a request answered NOT_FOUND has its ids uploaded again and is
  // sent again (max_reuploads times); when the stream ends because the
  // replica went away (UNAVAILABLE or CANCELLED, for the stream or for a
  // request in it) the requests not yet answered are sent again on a new
  // stream, in ring mode to the next replica. Answers already received are
  // kept, so nothing is computed twice that was answered. An error of the
  // stream itself that is not a replica going away is returned.
  // InvalidArgument for repeated request ids.
  absl::StatusOr<std::vector<QueryResult>> QueryBatch(
      const std::vector<StreamRequest>& requests,
      std::optional<std::chrono::milliseconds> deadline = std::nullopt);

  // Drops the held clouds of `ids`; the replicas keep them cached.
  void Forget(const std::vector<std::string>& ids) override;

  using Stats = CollisionServiceStats;
  Stats stats() const override;
  // Ring mode: the target the key goes to now; balancer mode: client.target.
  std::string CurrentTarget() const;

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
  explicit ReplicatedClient(std::unique_ptr<Impl> impl);
  std::unique_ptr<Impl> impl_;
};

}  // namespace scn::client
