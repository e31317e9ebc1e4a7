#include "core/benchmarks/query_rescore.h"

#include <algorithm>
#include <map>
#include <nlohmann/json.hpp>
#include <utility>
#include <vector>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"

namespace scn::benchmarks {

absl::StatusOr<planning::QueryLog> RescoreQuestions(const planning::QueryLog& log,
                                                    planning::ConfigurationScorer& scorer) {
  planning::QueryLog out = log;
  std::map<uint64_t, const planning::SceneRecord*> scene_of;
  for (const planning::SceneRecord& s : log.scenes) scene_of[s.scene_id] = &s;
  std::map<uint64_t, const planning::ObjectRecord*> object_of;
  for (const planning::ObjectRecord& o : log.objects) object_of[o.object_id] = &o;

  // Questions in the order they were asked: (id, pose or configuration, index).
  std::vector<std::pair<uint64_t, std::pair<bool, size_t>>> order;
  for (size_t i = 0; i < out.pose_questions.size(); ++i)
    order.push_back({out.pose_questions[i].question_id, {true, i}});
  for (size_t i = 0; i < out.config_questions.size(); ++i)
    order.push_back({out.config_questions[i].question_id, {false, i}});
  std::sort(order.begin(), order.end());

  bool have_scene = false;
  uint64_t current_scene = 0;
  auto use_scene = [&](uint64_t id, uint64_t question) -> absl::Status {
    if (have_scene && current_scene == id) return absl::OkStatus();
    const auto s = scene_of.find(id);
    if (s == scene_of.end()) {
      return absl::FailedPreconditionError(
          absl::StrCat("RescoreQuestions: question ", question, " names scene ", id,
                       ", which the log does not hold"));
    }
    SCN_RETURN_IF_ERROR(scorer.SetScene(s->second->cloud_B.data(),
                                        static_cast<int64_t>(s->second->cloud_B.size() / 3)));
    have_scene = true;
    current_scene = id;
    return absl::OkStatus();
  };
  std::map<uint64_t, planning::ObjectHandle> handles;
  auto handle_of = [&](uint64_t id, uint64_t question) -> absl::StatusOr<planning::ObjectHandle> {
    if (auto h = handles.find(id); h != handles.end()) return h->second;
    const auto o = object_of.find(id);
    if (o == object_of.end()) {
      return absl::FailedPreconditionError(
          absl::StrCat("RescoreQuestions: question ", question, " names object ", id,
                       ", which the log does not hold"));
    }
    SCN_ASSIGN_OR_RETURN(planning::ObjectHandle h,
                         scorer.AddObject(o->second->cloud_O.data(),
                                          static_cast<int64_t>(o->second->cloud_O.size() / 3)));
    handles[id] = h;
    return h;
  };

  RobotResult result;
  for (const auto& [id, which] : order) {
    if (which.first) {
      planning::PoseQuestion& q = out.pose_questions[which.second];
      SCN_RETURN_IF_ERROR(use_scene(q.scene_id, id));
      SCN_ASSIGN_OR_RETURN(const planning::ObjectHandle h, handle_of(q.object_id, id));
      const int64_t m = static_cast<int64_t>(q.index.size());
      q.probabilities.assign(m, 0.f);
      q.out_of_volume.assign(m, 0);
      if (m == 0) continue;
      SCN_RETURN_IF_ERROR(scorer.ScoreObjectPoses(h, q.poses_B.data(), m, q.probabilities.data(),
                                                  q.out_of_volume.data()));
      continue;
    }
    planning::ConfigQuestion& q = out.config_questions[which.second];
    SCN_RETURN_IF_ERROR(use_scene(q.scene_id, id));
    planning::ConfigurationQuery query;
    query.joints = q.joints.data();
    query.num_configs = static_cast<int64_t>(q.index.size());
    query.openings = q.openings.empty() ? nullptr : q.openings.data();
    query.num_openings = static_cast<int64_t>(q.openings.size());
    query.self_collision = q.self_collision;
    if (q.held_object_id >= 0) {
      SCN_ASSIGN_OR_RETURN(query.held, handle_of(static_cast<uint64_t>(q.held_object_id), id));
      query.X_HO = q.X_HO;
    }
    query.return_links = true;  // for the report's rows per link
    if (query.num_configs == 0) continue;
    SCN_RETURN_IF_ERROR(scorer.ScoreConfigurations(query, &result));
    q.probabilities = result.probabilities;
    q.out_of_volume = result.out_of_volume;
    q.num_links = result.num_links;
    q.link_probabilities = result.link_probabilities;
  }
  nlohmann::json info = nlohmann::json::parse(log.info_json, nullptr, false);
  if (!info.is_object()) info = nlohmann::json::object();
  info["threshold"] = scorer.threshold();
  info["rescored"] = true;
  out.info_json = info.dump();
  return out;
}

}  // namespace scn::benchmarks
