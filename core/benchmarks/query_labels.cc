#include "core/benchmarks/query_labels.h"

#include <algorithm>
#include <map>
#include <set>

#include "absl/strings/str_cat.h"
#include "core/benchmarks/robot_configs.h"
#include "core/common/status.h"
#include "core/geometry/mesh_properties.h"
#include "core/geometry/pose.h"
#include "core/geometry/pose_rows.h"
#include "core/robot/panda_model.h"

namespace scn::benchmarks {
namespace internal {

// Reads `dir`'s questions, labels them with `label` and writes the labels
// beside them.
template <typename Label>
absl::StatusOr<LabelStats> LabelDirectory(const std::string& dir, const Label& label) {
  SCN_ASSIGN_OR_RETURN(planning::QueryLog log,
                       planning::ReadQueryLog(dir + "/" + planning::kQuestionsFile));
  LabelStats stats;
  SCN_ASSIGN_OR_RETURN(std::vector<planning::QuestionLabels> labels, label(log, &stats));
  SCN_RETURN_IF_ERROR(WriteLabels(dir + "/" + planning::kLabelsFile, labels));
  return stats;
}

}  // namespace internal

using planning::QuestionLabels;

absl::StatusOr<std::vector<QuestionLabels>> LabelQuestions(const planning::QueryLog& log,
                                                           const QuestionGroundTruth& truth,
                                                           const panda::LinkCollisionModel& links,
                                                           LabelStats* stats_out) {
  if (truth.scene_W == nullptr) return absl::InvalidArgumentError("LabelQuestions: no scene");
  LabelStats stats;
  std::vector<QuestionLabels> out;
  auto mesh_of = [&](int64_t id) -> const CollisionMesh* {
    const auto it = truth.meshes_O.find(static_cast<uint64_t>(id));
    return it == truth.meshes_O.end() ? nullptr : it->second.get();
  };

  auto scene_of = [&](uint64_t scene_id) -> const CollisionScene& {
    const auto it = truth.scenes_W.find(scene_id);
    return it == truth.scenes_W.end() ? *truth.scene_W : *it->second;
  };

  for (const planning::PoseQuestion& q : log.pose_questions) {
    if (q.question_id < truth.from_question) continue;
    if (q.question_id >= truth.before_question) {
      ++stats.late;
      continue;
    }
    const CollisionScene& scene = scene_of(q.scene_id);
    const CollisionMesh* mesh = mesh_of(static_cast<int64_t>(q.object_id));
    if (mesh == nullptr) {
      ++stats.skipped;
      continue;
    }
    QuestionLabels l;
    l.question_id = q.question_id;
    l.labels.resize(q.index.size());
    for (size_t k = 0; k < q.index.size(); ++k) {
      const Pose X_WO = truth.X_WB * PoseFromRow12(&q.poses_B[12 * k]);
      l.labels[k] = scene.Collides(*mesh, X_WO) ? 1 : 0;
      stats.collisions += l.labels[k];
    }
    stats.items += static_cast<int64_t>(l.labels.size());
    ++stats.questions;
    out.push_back(std::move(l));
  }

  const RobotGroundTruth robot(links);
  for (const planning::ConfigQuestion& q : log.config_questions) {
    if (q.question_id < truth.from_question) continue;
    if (q.question_id >= truth.before_question) {
      ++stats.late;
      continue;
    }
    const CollisionScene& scene = scene_of(q.scene_id);
    const CollisionMesh* held = nullptr;
    if (q.held_object_id >= 0) {
      held = mesh_of(q.held_object_id);
      // Labelling the arm alone would call free what the held object hits.
      if (held == nullptr) {
        ++stats.skipped;
        continue;
      }
    }
    QuestionLabels l;
    l.question_id = q.question_id;
    l.num_links = panda::kNumLearnedLinks + (held != nullptr ? 1 : 0);
    const size_t m = q.index.size();
    l.labels.resize(m);
    l.link_labels.resize(m * l.num_links);
    for (size_t k = 0; k < m; ++k) {
      RobotConfig config;
      config.q = Eigen::Map<const panda::JointVector>(&q.joints[7 * k]);
      config.opening = q.openings[k];
      config.held = held != nullptr;
      uint8_t* link = &l.link_labels[k * l.num_links];
      robot.Label(scene, truth.X_WB, config, held, q.X_HO, link);
      uint8_t any = 0;
      for (int j = 0; j < l.num_links; ++j) any |= link[j];
      l.labels[k] = any;
      stats.collisions += any;
    }
    stats.items += static_cast<int64_t>(m);
    ++stats.questions;
    out.push_back(std::move(l));
  }
  if (stats_out != nullptr) *stats_out = stats;
  return out;
}

namespace {

// One world of an episode: every object's pose, which are out of the scene
// (fallen, or in the hand), and the held one.
struct World {
  std::vector<Pose> X_WO;
  std::vector<bool> out;
  int held = -1;
  Pose X_HO = Pose::Identity();
};

}  // namespace

absl::StatusOr<std::vector<QuestionLabels>> LabelEpisode(const planning::QueryLog& log,
                                                         const EpisodeTruth& truth,
                                                         const panda::LinkCollisionModel& links,
                                                         EpisodeLabelStats* stats_out) {
  if (truth.gripper_H == nullptr)
    return absl::InvalidArgumentError("LabelEpisode: no gripper mesh");
  const size_t n = truth.objects_W.size();
  for (const EpisodeTruth::AfterCommand& c : truth.history) {
    if (c.X_WO.size() != n || c.out.size() != n || c.held >= static_cast<int>(n)) {
      return absl::InvalidArgumentError(
          "LabelEpisode: a history entry does not list the episode's objects");
    }
  }
  // CollisionScene's frame T: the table top centred at the origin.
  Pose X_TW = Pose::Identity();
  if (truth.table_W)
    X_TW = Pose(Eigen::Translation3d(-truth.table_W->center_x_W_m, -truth.table_W->center_y_W_m, 0));

  // The worlds, and the first question id of each: the start, then one per
  // gripper event while the log and the history agree.
  std::vector<World> worlds(1);
  std::vector<uint64_t> first_question{0};
  for (size_t i = 0; i < n; ++i) {
    worlds[0].X_WO.push_back(truth.objects_W[i].X_WO);
    worlds[0].out.push_back(false);
  }
  std::vector<const planning::EventRecord*> gripper_events;
  for (const planning::EventRecord& e : log.events) {
    if (e.name == planning::kEventGripperClose || e.name == planning::kEventGripperOpen)
      gripper_events.push_back(&e);
  }
  EpisodeLabelStats stats;
  // The events the history covers: a command the planner issued as the
  // episode ended may never have reached the driver, so the history may be
  // shorter; a kind that differs within it means the two do not line up.
  const size_t common = std::min(gripper_events.size(), truth.history.size());
  bool agree = true;
  for (size_t k = 0; agree && k < common; ++k)
    agree = (gripper_events[k]->name == planning::kEventGripperClose) == truth.history[k].grasp;
  stats.history_mismatch = !agree;
  const size_t known = agree ? common : 0;
  for (size_t k = 0; k < known; ++k) {
    const EpisodeTruth::AfterCommand& c = truth.history[k];
    World w;
    w.X_WO = c.X_WO;
    w.out = c.out;
    w.held = c.held;
    w.X_HO = c.X_HO;
    worlds.push_back(std::move(w));
    first_question.push_back(gripper_events[k]->before_question_id);
  }
  const uint64_t last_known = gripper_events.size() > known
                                  ? gripper_events[known]->before_question_id
                                  : UINT64_MAX;

  std::vector<QuestionLabels> out;
  for (size_t k = 0; k < worlds.size(); ++k) {
    const World& world = worlds[k];
    const uint64_t from = first_question[k];
    const uint64_t to = k + 1 < worlds.size() ? first_question[k + 1] : last_known;
    if (to <= from) continue;
    // The scenes this world's questions name (and held objects with the
    // planner's X_HO): only those get a labelling scene.
    auto in_segment = [&](uint64_t id) { return id >= from && id < to; };
    std::set<uint64_t> scenes_named;
    std::map<uint64_t, Pose> held_X_HO;  // recorded held object -> the planner's X_HO, first seen
    for (const planning::PoseQuestion& q : log.pose_questions)
      if (in_segment(q.question_id)) scenes_named.insert(q.scene_id);
    for (const planning::ConfigQuestion& q : log.config_questions) {
      if (!in_segment(q.question_id)) continue;
      scenes_named.insert(q.scene_id);
      if (q.held_object_id >= 0) held_X_HO.emplace(static_cast<uint64_t>(q.held_object_id), q.X_HO);
    }
    if (scenes_named.empty()) continue;

    auto in_scene = [&](size_t i) { return !world.out[i] && static_cast<int>(i) != world.held; };
    auto make_scene = [&](bool with_table, int skip) {
      auto scene = std::make_shared<CollisionScene>();
      if (with_table && truth.table_W)
        scene->SetTable(truth.table_W->size_x_m, truth.table_W->size_y_m, truth.table_W->thickness_m);
      for (size_t i = 0; i < n; ++i) {
        if (static_cast<int>(i) != skip && in_scene(i))
          scene->AddObject(truth.objects_W[i].mesh_O, X_TW * world.X_WO[i]);
      }
      return scene;
    };
    // The object in the scene a note's target centroid (the seen points')
    // is nearest.
    auto target_of = [&](const planning::SceneNote& note) {
      const Vec3 p_W = truth.X_WB * note.target_centroid_B;
      int best = -1;
      double best_d = 0;
      for (size_t i = 0; i < n; ++i) {
        if (!in_scene(i)) continue;
        const Aabb box = ComputeBounds(truth.objects_W[i].mesh_O->mesh());
        const Vec3 c_W = world.X_WO[i] * (0.5 * (box.min + box.max));
        const double d = (c_W - p_W).norm();
        if (best < 0 || d < best_d) best = static_cast<int>(i), best_d = d;
      }
      return best;
    };

    QuestionGroundTruth segment;
    const std::shared_ptr<const CollisionScene> whole = make_scene(true, -1);
    segment.scene_W = whole.get();
    segment.X_WB = X_TW * truth.X_WB;
    segment.meshes_O[0] = truth.gripper_H;
    segment.from_question = from;
    segment.before_question = to;
    for (const planning::SceneNote& note : log.scene_notes) {
      if (!scenes_named.count(note.scene_id)) continue;
      const int skip =
          note.has_target && note.target == planning::SceneTarget::kNone ? target_of(note) : -1;
      segment.scenes_W[note.scene_id] = make_scene(note.with_table, skip);
    }
    if (world.held >= 0) {
      // The true held object in each recorded held object's frame, from
      // the first configuration that holds it (the planner's X_HO).
      const TriangleMesh& held_mesh = truth.objects_W[world.held].mesh_O->mesh();
      for (const auto& [id, X_HO] : held_X_HO) {
        if (id == 0) continue;  // object 0 is the gripper
        segment.meshes_O[id] =
            CollisionMesh::Create(TransformMesh(X_HO.inverse() * world.X_HO, held_mesh));
      }
    }
    // Its late count is the later worlds' questions: the episode's own
    // `late` is counted below.
    LabelStats part_stats;
    SCN_ASSIGN_OR_RETURN(std::vector<QuestionLabels> labels,
                         LabelQuestions(log, segment, links, &part_stats));
    for (QuestionLabels& l : labels) out.push_back(std::move(l));
    stats.questions += part_stats.questions;
    stats.skipped += part_stats.skipped;
    stats.items += part_stats.items;
    stats.collisions += part_stats.collisions;
    ++stats.segments;
  }
  for (const planning::PoseQuestion& q : log.pose_questions) stats.late += q.question_id >= last_known;
  for (const planning::ConfigQuestion& q : log.config_questions)
    stats.late += q.question_id >= last_known;
  if (stats_out != nullptr) *stats_out = stats;
  return out;
}

absl::StatusOr<EpisodeLabelStats> LabelEpisodeRecording(const std::string& dir,
                                                        const EpisodeTruth& truth,
                                                        const panda::LinkCollisionModel& links) {
  EpisodeLabelStats stats;
  SCN_ASSIGN_OR_RETURN(const LabelStats base,
                       internal::LabelDirectory(dir, [&](const planning::QueryLog& log,
                                                         LabelStats* s) {
                         auto labels = LabelEpisode(log, truth, links, &stats);
                         *s = stats;
                         return labels;
                       }));
  (void)base;
  return stats;
}

absl::Status WriteLabels(const std::string& path, const std::vector<QuestionLabels>& labels) {
  SCN_ASSIGN_OR_RETURN(std::unique_ptr<planning::QueryLogWriter> writer,
                       planning::QueryLogWriter::Create(path));
  SCN_RETURN_IF_ERROR(writer->Append(
      planning::RecordType::kInfo,
      absl::StrCat("{\"format\":\"scn-query-labels\",\"version\":", planning::kQueryLogVersion,
                   ",\"rule\":\"fcl contact, table included\"}")));
  for (const QuestionLabels& l : labels)
    SCN_RETURN_IF_ERROR(writer->Append(planning::RecordType::kLabels, planning::EncodeLabels(l)));
  return writer->Close();
}

absl::StatusOr<LabelStats> LabelRecording(const std::string& dir, const QuestionGroundTruth& truth,
                                          const panda::LinkCollisionModel& links) {
  return internal::LabelDirectory(dir, [&](const planning::QueryLog& log, LabelStats* stats) {
    return LabelQuestions(log, truth, links, stats);
  });
}

}  // namespace scn::benchmarks
