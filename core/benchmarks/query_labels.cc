#include "core/benchmarks/query_labels.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "core/benchmarks/robot_configs.h"
#include "core/common/status.h"
#include "core/geometry/mesh_properties.h"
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

absl::StatusOr<std::vector<QuestionLabels>> LabelEpisodeStart(
    const planning::QueryLog& log, const EpisodeStartTruth& start,
    const panda::LinkCollisionModel& links, LabelStats* stats) {
  if (start.gripper_H == nullptr)
    return absl::InvalidArgumentError("LabelEpisodeStart: no gripper mesh");
  // CollisionScene's frame T: the table top centred at the origin.
  Pose X_TW = Pose::Identity();
  if (start.table_W)
    X_TW = Pose(Eigen::Translation3d(-start.table_W->center_x_W_m, -start.table_W->center_y_W_m, 0));
  auto make_scene = [&](bool with_table, int skip) {
    auto scene = std::make_shared<CollisionScene>();
    if (with_table && start.table_W)
      scene->SetTable(start.table_W->size_x_m, start.table_W->size_y_m, start.table_W->thickness_m);
    for (size_t i = 0; i < start.objects_W.size(); ++i) {
      if (static_cast<int>(i) != skip)
        scene->AddObject(start.objects_W[i].mesh_O, X_TW * start.objects_W[i].X_WO);
    }
    return scene;
  };
  // The true object a note's target centroid (the seen points') is nearest.
  auto target_of = [&](const planning::SceneNote& note) {
    const Vec3 p_W = start.X_WB * note.target_centroid_B;
    int best = -1;
    double best_d = 0;
    for (size_t i = 0; i < start.objects_W.size(); ++i) {
      const Aabb box = ComputeBounds(start.objects_W[i].mesh_O->mesh());
      const Vec3 c_W = start.objects_W[i].X_WO * (0.5 * (box.min + box.max));
      const double d = (c_W - p_W).norm();
      if (best < 0 || d < best_d) best = static_cast<int>(i), best_d = d;
    }
    return best;
  };

  QuestionGroundTruth truth;
  const std::shared_ptr<const CollisionScene> whole = make_scene(true, -1);
  truth.scene_W = whole.get();
  truth.X_WB = X_TW * start.X_WB;
  truth.meshes_O[0] = start.gripper_H;
  for (const planning::SceneNote& note : log.scene_notes) {
    const int skip =
        note.has_target && note.target == planning::SceneTarget::kNone ? target_of(note) : -1;
    truth.scenes_W[note.scene_id] = make_scene(note.with_table, skip);
  }
  for (const planning::EventRecord& e : log.events) {
    if (e.name == planning::kEventGripperClose) {
      truth.before_question = std::min(truth.before_question, e.before_question_id);
    }
  }
  return LabelQuestions(log, truth, links, stats);
}

absl::StatusOr<LabelStats> LabelEpisodeRecording(const std::string& dir,
                                                 const EpisodeStartTruth& start,
                                                 const panda::LinkCollisionModel& links) {
  return internal::LabelDirectory(dir, [&](const planning::QueryLog& log, LabelStats* stats) {
    return LabelEpisodeStart(log, start, links, stats);
  });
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
