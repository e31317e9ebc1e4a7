#include "server/encoding_store.h"

#include <cmath>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "absl/strings/str_join.h"
#include "core/common/status.h"
#include "core/engine/robot_checker.h"
#include "core/robot/panda_model.h"
#include "server/content_hash.h"
#include "server/proto_codec.h"

namespace scn::service {
namespace {

// Finite clouds can still overflow float once moved by X_MW: refuse
// coordinates beyond kMaxCoordinateM, naming the point.
absl::Status BoundCloud(const float* values, int64_t n, const char* what) {
  for (int64_t i = 0; i < 3 * n; ++i)
    if (std::abs(values[i]) > kMaxCoordinateM)
      return absl::InvalidArgumentError(absl::StrFormat(
          "points: %s point %d has coordinate %g m, beyond +-%g m", what, i / 3, values[i],
          kMaxCoordinateM));
  return absl::OkStatus();
}

}  // namespace

EncodingStore::EncodingStore(const ServerConfig& config, EncodeObserver observer)
    : config_(config), observer_(std::move(observer)), cache_(config.cache_bytes) {}

void EncodingStore::AddChecker(std::shared_ptr<const LoadedChecker> checker) {
  const std::string name = checker->name;
  checkers_[name] = std::move(checker);
}

absl::StatusOr<std::shared_ptr<const LoadedChecker>> EncodingStore::FindChecker(
    const std::string& name) const {
  const std::string& n = name.empty() ? config_.default_checker : name;
  auto it = checkers_.find(n);
  if (it == checkers_.end()) {
    std::vector<std::string> names;
    for (const auto& [k, v] : checkers_) names.push_back(k);
    return absl::NotFoundError(absl::StrCat("checker ", Echo(n),
                                            " is not loaded; loaded: ", absl::StrJoin(names, ", ")));
  }
  return it->second;
}

absl::StatusOr<UploadResult> EncodingStore::Upload(const UploadInput& in, std::string* fields) {
  const char* what = in.is_scene ? "scene" : "object";
  SCN_ASSIGN_OR_RETURN(std::shared_ptr<const LoadedChecker> loaded, FindChecker(in.checker));
  *fields = absl::StrFormat("kind=%s checker=%s values=%d", what, loaded->name, in.num_values);
  if (in.num_values == 0)
    return absl::InvalidArgumentError(absl::StrCat("the ", what, " cloud is empty"));
  if (in.num_values % 3 != 0)
    return absl::InvalidArgumentError(absl::StrFormat(
        "points has %d values, not a multiple of 3 (x y z per point)", in.num_values));
  const int64_t n = in.num_values / 3;
  if (n > config_.max_cloud_points)
    return absl::ResourceExhaustedError(absl::StrFormat(
        "the %s cloud has %d points; this server takes at most %d (--max-cloud-points)", what, n,
        config_.max_cloud_points));
  if (in.x_wm_size != 0) SCN_RETURN_IF_ERROR(ValidateFrame(in.x_wm, in.x_wm_size, "x_wm"));

  Hasher128 h;
  h.Update(what);
  h.Update("\0", 1);
  h.Update(loaded->name);
  h.Update("\0", 1);
  if (in.x_wm_size != 0) h.Update(in.x_wm, sizeof(float) * 12);
  h.Update(in.points, sizeof(float) * in.num_values);
  UploadResult result;
  result.id = absl::StrCat(what, "-", h.Finish().Hex());
  *fields = absl::StrFormat("kind=%s checker=%s id=%s points=%d", what, loaded->name, result.id, n);

  result.entry = cache_.Lookup(result.id);
  result.cache_hit = result.entry != nullptr;
  absl::StrAppend(fields, result.cache_hit ? " cache=hit" : " cache=miss");
  if (result.cache_hit) return result;

  SCN_RETURN_IF_ERROR(ValidateCloud(in.points, n, config_.max_cloud_points, what));
  SCN_RETURN_IF_ERROR(BoundCloud(in.points, n, what));
  auto e = std::make_shared<CacheEntry>();
  e->id = result.id;
  e->checker = loaded->name;
  if (in.is_scene) {
    e->kind = CacheEntry::Kind::kScene;
    std::vector<float> cloud_M;
    const float* cloud = in.points;
    if (in.x_wm_size != 0) {
      e->has_frame = true;
      e->X_WM = PoseFromRow12(in.x_wm);
      e->X_MW = e->X_WM.inverse();
      cloud_M.resize(in.num_values);
      const Mat3 R = e->X_MW.linear();
      const Vec3 t = e->X_MW.translation();
      for (int64_t i = 0; i < n; ++i) {
        const Vec3 p(in.points[3 * i], in.points[3 * i + 1], in.points[3 * i + 2]);
        const Vec3 q = R * p + t;
        for (int k = 0; k < 3; ++k) cloud_M[3 * i + k] = static_cast<float>(q[k]);
      }
      cloud = cloud_M.data();
    }
    SCN_ASSIGN_OR_RETURN(e->scene, loaded->checker->EncodeScene(cloud, n));
    e->bytes = e->scene->bytes() + sizeof(CacheEntry);
    if (observer_) observer_("scene", e->scene->encode_seconds);
  } else {
    e->kind = CacheEntry::Kind::kObject;
    SCN_ASSIGN_OR_RETURN(e->object, loaded->checker->EncodeObject(in.points, n));
    e->bytes = e->object->bytes() + sizeof(CacheEntry);
    if (observer_) observer_("object", e->object->encode_seconds);
  }
  cache_.Insert(e);
  result.entry = std::move(e);
  return result;
}

absl::StatusOr<std::shared_ptr<const CacheEntry>> EncodingStore::LookupObject(
    const std::string& id, const char* field, const CacheEntry& scene) {
  auto e = cache_.Lookup(id);
  if (e == nullptr)
    return absl::NotFoundError(absl::StrCat(
        "object ", Echo(id), " (", field,
        ") is not in the cache (never uploaded, released or evicted): upload it again"));
  if (e->kind != CacheEntry::Kind::kObject)
    return absl::InvalidArgumentError(
        absl::StrCat(Echo(id), " is a scene id; ", field, " needs an object id"));
  if (e->checker != scene.checker)
    return absl::InvalidArgumentError(absl::StrCat(
        "object ", Echo(id), " was encoded by checker '", e->checker, "' but scene ",
        Echo(scene.id), " by '", scene.checker, "': upload the object for the scene's checker"));
  return e;
}

absl::StatusOr<QueryJob> EncodingStore::Resolve(const QuerySpec& spec, float* threshold) {
  QueryJob job;
  job.scene = cache_.Lookup(spec.scene_id);
  if (job.scene == nullptr)
    return absl::NotFoundError(absl::StrCat(
        "scene ", Echo(spec.scene_id),
        " is not in the cache (never uploaded, released or evicted): upload it again"));
  if (job.scene->kind != CacheEntry::Kind::kScene)
    return absl::InvalidArgumentError(
        absl::StrCat(Echo(spec.scene_id), " is an object id; scene_id needs a scene id"));
  SCN_ASSIGN_OR_RETURN(job.checker, FindChecker(job.scene->checker));
  *threshold = spec.threshold.has_value() ? *spec.threshold
                                          : static_cast<float>(job.checker->caps.default_threshold);
  if (!spec.robot && !spec.trajectory) {
    SCN_ASSIGN_OR_RETURN(job.object, LookupObject(spec.object_id, "poses.object_id", *job.scene));
    job.poses = spec.poses;
    job.rows = spec.poses.n;
    job.key = absl::StrCat(job.scene->id, "|", job.object->id);
    return job;
  }
  if (!job.checker->robot)
    return absl::FailedPreconditionError(absl::StrCat(
        "checker '", job.checker->name,
        "' does not answer robot queries on this server (started with --no-robot?)"));
  if (!spec.object_id.empty()) {
    SCN_ASSIGN_OR_RETURN(job.object,
                         LookupObject(spec.object_id,
                                      spec.trajectory ? "trajectory.attached_object_id"
                                                      : "robot.attached_object_id",
                                      *job.scene));
  }
  const int links = panda::kNumLearnedLinks + (job.object ? 1 : 0);
  if (spec.trajectory) {
    // A trajectory query is one engine call sequence of its own (its waves
    // already batch every rollout), so it is never merged: a unique key.
    job.trajectory = true;
    job.trajectory_input = spec.trajectory_input;
    job.trajectory_input.rollouts.threshold = *threshold;
    job.rows = RobotCollisionChecker::NumChecks(spec.trajectory_input.rollouts) * links;
    job.key = absl::StrCat(job.scene->id, "|trajectory|", next_trajectory_key_.fetch_add(1));
    return job;
  }
  job.robot = true;
  job.robot_input = spec.robot_input;
  job.rows = spec.robot_input.configs.num_configs * links;
  job.key = absl::StrCat(job.scene->id, "|robot|", job.object ? job.object->id : std::string());
  return job;
}

}  // namespace scn::service
