// The collision service behind core/planning's ConfigurationScorer: the
// planner's algorithms run unchanged whether they score in process
// (InProcessScorer) or through scn_server (this adapter).
//
// Frames: W = B, the robot base. The scene is uploaded with X_BM, the pose
// of the checker's scene volume in B (InProcessScorer takes its inverse,
// X_MB); robot queries put the base at the identity; object poses are X_BO.
//
// Faults are the service's to handle (client/collision_service.h): over a
// ReplicatedClient, with one target or a ring of replicas, UNAVAILABLE is
// retried and failed over, and a NOT_FOUND for the scene or a held object
// (a restart, an eviction, a key that moved) is met by the service
// uploading the cloud again there and repeating the query; over a bare
// CollisionClient the NOT_FOUND comes back. This adapter keeps no clouds,
// only the ids it issued: an id it did not issue is NotFound before
// anything is sent. Every error comes back with the call named.
//
// Thread safety: Score* calls may run concurrently (the ids are guarded);
// SetScene, AddObject and ReleaseObject must not run concurrently with
// anything, as the interface says.
#pragma once

#include <cstdint>
#include <memory>
#include <mutex>
#include <set>
#include <string>

#include "client/collision_client.h"
#include "client/collision_service.h"
#include "core/planning/configuration_scorer.h"

namespace scn::client {

struct ServiceScorerOptions {
  std::string checker;            // "" : the server's default checker
  Pose X_BM = Pose::Identity();   // the checker's scene volume in the base frame
};

struct ServiceScorerStats {
  int scene_uploads = 0, object_uploads = 0;
  // The service's CollisionServiceStats::reuploads since the scorer was
  // created (ids it uploaded again after NOT_FOUND, for every caller of it).
  int64_t reuploads = 0;
  int64_t queries = 0, configurations = 0, poses = 0;
  int64_t rollouts = 0, checks_scored = 0;  // trajectory queries
  // Robot and trajectory requests' timings (QueryTiming), summed, in us.
  QueryTiming timing;
};

class ServiceScorer : public planning::ConfigurationScorer {
 public:
  // Asks the server which checker answers (and its threshold) and that it
  // answers robot queries. `service` must outlive the scorer. Errors:
  // the server's (UNAVAILABLE when it cannot be reached), NotFound for an
  // unknown checker, FailedPrecondition when it has no robot queries,
  // InvalidArgument for a planner_threshold the model reports that is not
  // a number in (0, 1).
  static absl::StatusOr<std::unique_ptr<ServiceScorer>> Create(
      CollisionService* service, const ServiceScorerOptions& options = {});

  absl::Status SetScene(const float* cloud_B, int64_t n) override;
  absl::StatusOr<planning::ObjectHandle> AddObject(const float* cloud_O, int64_t n) override;
  absl::Status ReleaseObject(const planning::ObjectHandle& object) override;
  absl::Status ScoreConfigurations(const planning::ConfigurationQuery& query,
                                   RobotResult* result) const override;
  // One trajectory request (TrajectoryQuery: float32 rows, the server
  // interpolates and cuts each rollout at its first collision), split by
  // whole rollouts only where the server's limits demand it.
  absl::Status ScoreTrajectories(const planning::TrajectoryScoringQuery& query,
                                 ::scn::TrajectoryResult* result) const override;
  absl::Status ScoreObjectPoses(const planning::ObjectHandle& object, const float* poses_B,
                                int64_t n, float* probabilities,
                                uint8_t* out_of_volume) const override;
  // The checker's operating point for the planner: the model's
  // "planner_threshold" metadata when it carries one (chosen on the
  // episodes), else the checker's default threshold. A user's override
  // comes on top (planning::ResolveThresholds).
  double threshold() const override { return threshold_; }
  // "planner_threshold" or "default_threshold".
  std::string threshold_source() const override { return threshold_source_; }
  // The model's per-question points: "planner_threshold.gripper_pose",
  // ".configuration" and ".mppi" metadata (0 where absent).
  planning::ThresholdOverrides question_thresholds() const override {
    return question_thresholds_;
  }

  const std::string& checker() const { return checker_; }
  ServiceScorerStats stats() const;

 private:
  ServiceScorer(CollisionService* service, const ServiceScorerOptions& options, std::string checker,
                double threshold, std::string threshold_source, int64_t max_configs_per_request,
                int64_t max_poses_per_request, int64_t max_checks_per_request);
  // Checks the held handle and returns the scene id; `call` names the caller.
  absl::StatusOr<std::string> QueryTarget(const planning::ObjectHandle& held,
                                          const char* call) const;
  std::string SceneId() const;

  CollisionService* service_;
  int64_t reuploads_at_create_ = 0;
  ServiceScorerOptions options_;
  std::string checker_;
  double threshold_;
  std::string threshold_source_;
  planning::ThresholdOverrides question_thresholds_;
  // The server's limits (ServerInfo): larger queries are split into
  // requests of at most these, so a planner's batch size never depends on
  // how the server was started.
  int64_t max_configs_per_request_;
  int64_t max_poses_per_request_;
  int64_t max_checks_per_request_;
  mutable std::mutex mu_;
  std::string scene_id_;
  std::set<std::string> object_ids_;  // issued by AddObject, not yet released
  mutable ServiceScorerStats stats_;
};

}  // namespace scn::client
