#include "client/service_scorer.h"

#include <algorithm>
#include <limits>
#include <string>
#include <utility>

#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "client/replicated_client.h"
#include "core/common/status.h"

namespace scn::client {
namespace {

void AddTiming(const QueryTiming& t, QueryTiming* sum) {
  sum->queue_us += t.queue_us;
  sum->compute_us += t.compute_us;
  sum->kinematics_us += t.kinematics_us;
  sum->scoring_us += t.scoring_us;
  sum->client_encode_us += t.client_encode_us;
  sum->client_decode_us += t.client_decode_us;
  sum->batch_rows += t.batch_rows;
  sum->batch_requests += t.batch_requests;
}

absl::Status Named(const absl::Status& s, const char* call) {
  if (s.ok()) return s;
  return absl::Status(s.code(), absl::StrCat("ServiceScorer::", call, ": ", s.message()));
}

struct ChosenThreshold {
  double value;
  std::string source;  // ServiceScorer::threshold_source()
  planning::ThresholdOverrides questions;  // the model's per-question points
};

// A threshold in (0, 1) from the checker's metadata `key`, 0 when absent.
absl::StatusOr<double> MetadataThreshold(const CheckerSummary& c, const std::string& key) {
  auto it = c.metadata.find(key);
  if (it == c.metadata.end()) return 0.0;
  double t = 0;
  if (!absl::SimpleAtod(it->second, &t) || !(t > 0 && t < 1))
    return absl::InvalidArgumentError(absl::StrCat("ServiceScorer: checker '", c.name,
                                                   "' reports ", key, " '", it->second,
                                                   "', not a number in (0, 1)"));
  return t;
}

// The model's planner operating point, else the checker's default (a
// user's override is applied by planning::ResolveThresholds, above the
// scorer). A planner_threshold the server reports but that
// does not parse, or lies outside (0, 1), is an error rather than a silent
// fallback: the planner would run at another operating point than the
// model card chose.
absl::StatusOr<ChosenThreshold> ChooseThreshold(const CheckerSummary& c) {
  ChosenThreshold chosen{c.default_threshold, "default_threshold", {}};
  SCN_ASSIGN_OR_RETURN(const double planner, MetadataThreshold(c, "planner_threshold"));
  if (planner > 0) chosen = {planner, "planner_threshold", {}};
  SCN_ASSIGN_OR_RETURN(chosen.questions.gripper_pose,
                       MetadataThreshold(c, "planner_threshold.gripper_pose"));
  SCN_ASSIGN_OR_RETURN(chosen.questions.configuration,
                       MetadataThreshold(c, "planner_threshold.configuration"));
  SCN_ASSIGN_OR_RETURN(chosen.questions.mppi, MetadataThreshold(c, "planner_threshold.mppi"));
  return chosen;
}

}  // namespace

absl::StatusOr<std::unique_ptr<ServiceScorer>> ServiceScorer::Create(
    CollisionService* service, const ServiceScorerOptions& options) {
  if (service == nullptr) return absl::InvalidArgumentError("ServiceScorer: no service");
  absl::StatusOr<ServerInfo> info = service->GetServerInfo();
  if (!info.ok()) return Named(info.status(), "Create (GetServerInfo)");
  const std::string name = options.checker.empty() ? info->default_checker : options.checker;
  for (const CheckerSummary& c : info->checkers) {
    if (c.name != name) continue;
    if (!c.robot_queries) {
      return absl::FailedPreconditionError(absl::StrCat(
          "ServiceScorer: checker '", name, "' answers no robot queries (start the server with --robot)"));
    }
    SCN_ASSIGN_OR_RETURN(ChosenThreshold threshold, ChooseThreshold(c));
    std::unique_ptr<ServiceScorer> scorer(
        new ServiceScorer(service, options, name, threshold.value, std::move(threshold.source),
                          info->max_configs_per_request, info->max_poses_per_request,
                          info->max_checks_per_request));
    scorer->question_thresholds_ = threshold.questions;
    return scorer;
  }
  std::string names;
  for (const CheckerSummary& c : info->checkers) absl::StrAppend(&names, names.empty() ? "" : ", ", c.name);
  return absl::NotFoundError(
      absl::StrCat("ServiceScorer: the server has no checker '", name, "' (loaded: ", names, ")"));
}

ServiceScorer::ServiceScorer(CollisionService* service, const ServiceScorerOptions& options,
                             std::string checker, double threshold, std::string threshold_source,
                             int64_t max_configs_per_request, int64_t max_poses_per_request,
                             int64_t max_checks_per_request)
    : service_(service),
      reuploads_at_create_(service->stats().reuploads),
      options_(options),
      checker_(std::move(checker)),
      threshold_(threshold),
      threshold_source_(std::move(threshold_source)),
      // A server that reports no limit (0) gets every query whole.
      max_configs_per_request_(max_configs_per_request > 0 ? max_configs_per_request
                                                           : std::numeric_limits<int64_t>::max()),
      max_poses_per_request_(max_poses_per_request > 0 ? max_poses_per_request
                                                       : std::numeric_limits<int64_t>::max()),
      max_checks_per_request_(max_checks_per_request > 0 ? max_checks_per_request
                                                         : std::numeric_limits<int64_t>::max()) {}

absl::Status ServiceScorer::SetScene(const float* cloud_B, int64_t n) {
  if (cloud_B == nullptr || n <= 0) {
    return absl::InvalidArgumentError("ServiceScorer::SetScene: empty scene cloud");
  }
  absl::StatusOr<UploadResult> r = service_->UploadScene(cloud_B, n, &options_.X_BM, checker_);
  if (!r.ok()) return Named(r.status(), "SetScene (UploadScene)");
  std::string replaced;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (scene_id_ != r->id) replaced = std::move(scene_id_);
    scene_id_ = r->id;
    ++stats_.scene_uploads;
  }
  // The replaced scene is not queried again: the service need not keep its
  // cloud for re-uploads (the server's cache keeps it until evicted, as
  // other planners may share it).
  if (!replaced.empty()) service_->Forget({replaced});
  return absl::OkStatus();
}

absl::StatusOr<planning::ObjectHandle> ServiceScorer::AddObject(const float* cloud_O, int64_t n) {
  if (cloud_O == nullptr || n <= 0) {
    return absl::InvalidArgumentError("ServiceScorer::AddObject: empty object cloud");
  }
  absl::StatusOr<UploadResult> r = service_->UploadObject(cloud_O, n, checker_);
  if (!r.ok()) return Named(r.status(), "AddObject (UploadObject)");
  std::lock_guard<std::mutex> lock(mu_);
  object_ids_.insert(r->id);
  ++stats_.object_uploads;
  return planning::ObjectHandle{r->id};
}

absl::Status ServiceScorer::ReleaseObject(const planning::ObjectHandle& object) {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (object_ids_.erase(object.id) == 0) {
      return absl::NotFoundError(
          absl::StrCat("ServiceScorer::ReleaseObject: unknown object '", object.id, "'"));
    }
  }
  // The service may have dropped it already (a restart): not an error here.
  absl::StatusOr<int> r = service_->Release({object.id});
  return r.ok() ? absl::OkStatus() : Named(r.status(), "ReleaseObject (Release)");
}

std::string ServiceScorer::SceneId() const {
  std::lock_guard<std::mutex> lock(mu_);
  return scene_id_;
}

absl::Status ServiceScorer::ScoreConfigurations(const planning::ConfigurationQuery& query,
                                                RobotResult* result) const {
  if (query.num_configs <= 0 || query.joints == nullptr) {
    return absl::InvalidArgumentError("ServiceScorer::ScoreConfigurations: no configurations");
  }
  if (query.held.valid()) {
    std::lock_guard<std::mutex> lock(mu_);
    if (object_ids_.count(query.held.id) == 0) {
      return absl::NotFoundError(absl::StrCat(
          "ServiceScorer::ScoreConfigurations: unknown held object '", query.held.id, "'"));
    }
  }
  const std::string scene_id = SceneId();
  if (scene_id.empty()) {
    return absl::FailedPreconditionError(
        "ServiceScorer::ScoreConfigurations: no scene (call SetScene first)");
  }
  const int64_t Q = query.num_configs;
  const bool per_config_openings = query.openings != nullptr && query.num_openings == Q && Q > 1;
  RobotResult all;
  for (int64_t begin = 0; begin < Q; begin += max_configs_per_request_) {
    const int64_t n = std::min(max_configs_per_request_, Q - begin);
    RobotQuery rq;
    rq.joints.assign(query.joints + 7 * begin, query.joints + 7 * (begin + n));
    if (per_config_openings) {
      rq.openings.assign(query.openings + begin, query.openings + begin + n);
    } else if (query.openings != nullptr && query.num_openings > 0) {
      rq.openings.assign(query.openings, query.openings + query.num_openings);
    }
    rq.attached_object_id = query.held.id;
    rq.X_HO = query.X_HO;
    rq.self_collision = query.self_collision;
    rq.return_links = query.return_links;
    absl::StatusOr<QueryResult> r = service_->QueryRobot(scene_id, rq);
    if (!r.ok()) return Named(r.status(), "ScoreConfigurations (QueryRobot)");
    if (r->probabilities.size() != static_cast<size_t>(n)) {
      return absl::InternalError(absl::StrCat("ServiceScorer: the service answered ",
                                              r->probabilities.size(), " configurations for ", n));
    }
    {
      std::lock_guard<std::mutex> lock(mu_);
      AddTiming(r->timing, &stats_.timing);
    }
    auto append = [](auto& to, const auto& from) { to.insert(to.end(), from.begin(), from.end()); };
    append(all.probabilities, r->probabilities);
    append(all.out_of_volume, r->out_of_volume);
    append(all.self_collision, r->self_collision);
    append(all.within_limits, r->within_limits);
    all.num_links = r->num_links;
    append(all.link_probabilities, r->link_probabilities);
    append(all.link_out_of_volume, r->link_out_of_volume);
  }
  *result = std::move(all);
  std::lock_guard<std::mutex> lock(mu_);
  ++stats_.queries;
  stats_.configurations += Q;
  return absl::OkStatus();
}

absl::StatusOr<std::string> ServiceScorer::QueryTarget(const planning::ObjectHandle& held,
                                                      const char* call) const {
  std::lock_guard<std::mutex> lock(mu_);
  if (held.valid() && object_ids_.count(held.id) == 0) {
    return absl::NotFoundError(
        absl::StrCat("ServiceScorer::", call, ": unknown held object '", held.id, "'"));
  }
  if (scene_id_.empty()) {
    return absl::FailedPreconditionError(
        absl::StrCat("ServiceScorer::", call, ": no scene (call SetScene first)"));
  }
  return scene_id_;
}

absl::Status ServiceScorer::ScoreTrajectories(const planning::TrajectoryScoringQuery& query,
                                              ::scn::TrajectoryResult* result) const {
  if (query.num_rollouts < 0 || (query.num_rollouts > 0 && (query.joints == nullptr ||
                                                            query.waypoint_counts == nullptr))) {
    return absl::InvalidArgumentError("ServiceScorer::ScoreTrajectories: no rollouts");
  }
  SCN_ASSIGN_OR_RETURN(const std::string scene_id, QueryTarget(query.held, "ScoreTrajectories"));
  const int64_t R = query.num_rollouts;
  const int64_t C = std::max(query.checks_per_segment, 1);
  ::scn::TrajectoryResult all;
  const float* joints = query.joints;
  for (int64_t begin = 0; begin < R;) {
    // Whole rollouts while both of the server's limits hold (at least one).
    int64_t end = begin, rows = 0, checks = 0;
    while (end < R) {
      const int64_t w = std::max<int32_t>(query.waypoint_counts[end], 0);
      if (end > begin &&
          (rows + 1 + w > max_configs_per_request_ || checks + w * C > max_checks_per_request_))
        break;
      rows += 1 + w;
      checks += w * C;
      ++end;
    }
    TrajectoryRequest request;
    request.rollouts = query;
    request.rollouts.joints = joints;
    request.rollouts.waypoint_counts = query.waypoint_counts + begin;
    request.rollouts.num_rollouts = end - begin;
    request.attached_object_id = query.held.id;
    absl::StatusOr<TrajectoryQueryResult> r =
        service_->QueryTrajectories(scene_id, request, query.threshold);
    if (!r.ok()) return Named(r.status(), "ScoreTrajectories (QueryTrajectories)");
    {
      std::lock_guard<std::mutex> lock(mu_);
      AddTiming(r->timing, &stats_.timing);
    }
    auto append = [](auto& to, const auto& from) { to.insert(to.end(), from.begin(), from.end()); };
    append(all.first_collision, r->first_collision);
    append(all.cause, r->cause);
    append(all.max_probability, r->max_probability);
    append(all.step_probabilities, r->step_probabilities);
    all.checks_scored += r->checks_scored;
    all.kinematics_seconds += r->kinematics_seconds;
    all.scoring_seconds += r->scoring_seconds;
    joints += 7 * rows;
    begin = end;
  }
  *result = std::move(all);
  std::lock_guard<std::mutex> lock(mu_);
  ++stats_.queries;
  stats_.rollouts += R;
  stats_.checks_scored += result->checks_scored;
  return absl::OkStatus();
}

absl::Status ServiceScorer::ScoreObjectPoses(const planning::ObjectHandle& object,
                                             const float* poses_B, int64_t n, float* probabilities,
                                             uint8_t* out_of_volume) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (object_ids_.count(object.id) == 0) {
      return absl::NotFoundError(
          absl::StrCat("ServiceScorer::ScoreObjectPoses: unknown object '", object.id, "'"));
    }
  }
  const std::string scene_id = SceneId();
  if (scene_id.empty()) {
    return absl::FailedPreconditionError(
        "ServiceScorer::ScoreObjectPoses: no scene (call SetScene first)");
  }
  for (int64_t begin = 0; begin < n; begin += max_poses_per_request_) {
    const int64_t m = std::min(max_poses_per_request_, n - begin);
    const float* chunk = poses_B + 12 * begin;
    absl::StatusOr<QueryResult> r = service_->QueryPoses(scene_id, object.id, chunk, m);
    if (!r.ok()) return Named(r.status(), "ScoreObjectPoses (QueryPoses)");
    if (r->probabilities.size() != static_cast<size_t>(m) ||
        r->out_of_volume.size() != static_cast<size_t>(m)) {
      return absl::InternalError(absl::StrCat("ServiceScorer: the service answered ",
                                              r->probabilities.size(), " poses for ", m));
    }
    std::copy(r->probabilities.begin(), r->probabilities.end(), probabilities + begin);
    std::copy(r->out_of_volume.begin(), r->out_of_volume.end(), out_of_volume + begin);
  }
  std::lock_guard<std::mutex> lock(mu_);
  ++stats_.queries;
  stats_.poses += n;
  return absl::OkStatus();
}

ServiceScorerStats ServiceScorer::stats() const {
  ServiceScorerStats out;
  {
    std::lock_guard<std::mutex> lock(mu_);
    out = stats_;
  }
  out.reuploads = service_->stats().reuploads - reuploads_at_create_;
  return out;
}

}  // namespace scn::client
