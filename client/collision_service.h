// The collision service (scn.collision.v1) as its C++ callers see it: one
// interface over one channel (CollisionClient, client/collision_client.h)
// and over replicas (ReplicatedClient, client/replicated_client.h: a
// balancer or a client-side ring, with failover and the re-upload of lost
// clouds). The planner's scorer (client/service_scorer.h) and the tools take
// a CollisionService and do not care which. No proto or gRPC types here.
//
// Frames: W is the caller's world frame. A scene uploaded with X_WM (the
// pose of the checker's scene volume in W) takes query poses X_WO in W;
// without it W is the model frame M. Object clouds are in the object's own
// frame O. Robot queries put the Panda base at X_WB (none: W is the base
// frame) and a held object at X_HO in the hand frame H. Units: metres,
// radians.
//
// Layouts (caller-owned, row-major float32, those of
// core/engine/collision_checker.h): clouds n x 3 [x y z]; poses n x 12
// [R row-major, then t]. Robot joints Q x 7 float64.
//
// Ids: an upload returns a content hash of the cloud, its X_WM and checker,
// so uploading the same cloud again anywhere gives the same id; every call
// is idempotent and may be sent again.
//
// Errors: absl::Status with the server's code and message (InvalidArgument
// for bad clouds or poses, NotFound for an id the serving replica does not
// hold, ResourceExhausted over its limits, Unavailable when it cannot be
// reached after the implementation's retries). The public entry points
// reject what would make the client itself read out of bounds (negative
// counts, null arrays with n > 0) with InvalidArgument and send nothing;
// everything else is checked by the server.
//
// Lost ids: a replica that restarted, or that a key moved to, answers
// NOT_FOUND for ids uploaded elsewhere. ReplicatedClient uploads them again
// and repeats the query; CollisionClient returns the NOT_FOUND.
//
// Thread safety: every call may come from any thread, concurrently.
#pragma once

#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/engine/robot_query.h"
#include "core/geometry/types.h"

namespace scn::client {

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
  // Robot and trajectory queries, within compute_us.
  int64_t kinematics_us = 0;
  int64_t scoring_us = 0;
  // Measured by the client (CollisionClient): building the request message
  // from the caller's arrays, and the answer from the response message.
  int64_t client_encode_us = 0;
  int64_t client_decode_us = 0;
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

// A trajectory query (core/engine/robot_query.h, RobotTrajectories: R
// rollouts of float32 starts and waypoints, C checks a segment, cut at each
// rollout's first collision). The arrays are the caller's and must stay
// valid for the call; rollouts.threshold is not sent (the call's threshold
// argument is).
struct TrajectoryRequest {
  RobotTrajectories rollouts;
  std::optional<Pose> X_WB;  // robot base in W; none: identity
  std::string attached_object_id;  // at rollouts.X_HO in the hand
};

// The answer: the engine's TrajectoryResult (R values per field; the
// kinematics and scoring seconds are the server's) and what the service adds.
struct TrajectoryQueryResult : TrajectoryResult {
  uint64_t request_id = 0;
  float threshold = 0;
  QueryTiming timing;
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
  int64_t max_checks_per_request = 0;  // trajectory queries (0: an older server)
  int64_t cache_entries = 0, cache_bytes = 0, cache_budget_bytes = 0;
  int64_t cache_hits = 0, cache_misses = 0, cache_evictions = 0;
  bool auth_required = false, tls = false;
  double uptime_seconds = 0;
  std::string replica_name;  // the server's --replica-name
};

// What a service did on its own so that its caller saw answers, counted
// since it was created (zeros for one channel, which does neither).
struct CollisionServiceStats {
  int64_t reuploads = 0;  // ids uploaded again after NOT_FOUND
  int64_t failovers = 0;  // ring mode: calls moved off a replica that went away
  int64_t resent = 0;     // streamed requests sent again after a broken stream
};

class CollisionService {
 public:
  virtual ~CollisionService() = default;

  // cloud_W: n x 3. X_WM: the scene volume's pose in W, or null for W = M.
  // An empty checker means the server's default.
  absl::StatusOr<UploadResult> UploadScene(const float* cloud_W, int64_t n,
                                           const Pose* X_WM = nullptr,
                                           const std::string& checker = "");
  // cloud_O: n x 3 in the object's frame O.
  absl::StatusOr<UploadResult> UploadObject(const float* cloud_O, int64_t n,
                                            const std::string& checker = "");

  // Scores n poses X_WO (poses_W: n x 12) of `object_id` in `scene_id`.
  // threshold: collision iff probability > it; none: the checker's.
  absl::StatusOr<QueryResult> QueryPoses(const std::string& scene_id, const std::string& object_id,
                                         const float* poses_W, int64_t n,
                                         std::optional<float> threshold = std::nullopt);
  // Scores query.joints.size() / 7 configurations in `scene_id`.
  absl::StatusOr<QueryResult> QueryRobot(const std::string& scene_id, const RobotQuery& query,
                                         std::optional<float> threshold = std::nullopt);

  // Checks query.rollouts.num_rollouts rollouts in `scene_id`, each cut at
  // its first collision. threshold: none, the checker's.
  absl::StatusOr<TrajectoryQueryResult> QueryTrajectories(
      const std::string& scene_id, const TrajectoryRequest& query,
      std::optional<float> threshold = std::nullopt);

  // Drops `ids` from the serving replica's cache (and the client's copies of
  // their clouds); the number released, ids it did not hold in `not_found`.
  absl::StatusOr<int> Release(const std::vector<std::string>& ids,
                              std::vector<std::string>* not_found = nullptr);
  // The serving replica's checkers, limits and cache (replica_name says
  // which replica answered).
  absl::StatusOr<ServerInfo> GetServerInfo();

  // The caller will not query `ids` again: a service that keeps clouds to
  // upload them again drops its copies, leaving the server's cache alone
  // (unlike Release; e.g. a scene that a newer one replaced, which other
  // callers may share). A service that keeps nothing ignores it.
  virtual void Forget(const std::vector<std::string>& ids) { (void)ids; }

  virtual CollisionServiceStats stats() const = 0;

 protected:
  // Hooks: the public entry points have checked the counts and pointers.
  virtual absl::StatusOr<UploadResult> DoUploadScene(const float* cloud_W, int64_t n,
                                                     const Pose* X_WM,
                                                     const std::string& checker) = 0;
  virtual absl::StatusOr<UploadResult> DoUploadObject(const float* cloud_O, int64_t n,
                                                      const std::string& checker) = 0;
  virtual absl::StatusOr<QueryResult> DoQueryPoses(const std::string& scene_id,
                                                   const std::string& object_id,
                                                   const float* poses_W, int64_t n,
                                                   std::optional<float> threshold) = 0;
  virtual absl::StatusOr<QueryResult> DoQueryRobot(const std::string& scene_id,
                                                   const RobotQuery& query,
                                                   std::optional<float> threshold) = 0;
  virtual absl::StatusOr<TrajectoryQueryResult> DoQueryTrajectories(
      const std::string& scene_id, const TrajectoryRequest& query,
      std::optional<float> threshold) = 0;
  virtual absl::StatusOr<int> DoRelease(const std::vector<std::string>& ids,
                                        std::vector<std::string>* not_found) = 0;
  virtual absl::StatusOr<ServerInfo> DoGetServerInfo() = 0;

  // InvalidArgument (naming `call` and `what`) unless n >= 0 and `data` is
  // set when n > 0.
  static absl::Status CheckArray(const char* call, const char* what, const float* data, int64_t n);
};

}  // namespace scn::client
