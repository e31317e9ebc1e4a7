#include "core/benchmarks/query_labels.h"

#include "absl/strings/str_cat.h"
#include "core/benchmarks/robot_configs.h"
#include "core/common/status.h"
#include "core/geometry/pose_rows.h"
#include "core/robot/panda_model.h"

namespace scn::benchmarks {

using planning::QuestionLabels;

absl::StatusOr<std::vector<QuestionLabels>> LabelQuestions(const planning::QueryLog& log,
                                                           const QuestionGroundTruth& truth,
                                                           const panda::LinkCollisionModel& links,
                                                           LabelStats* stats_out) {
  if (truth.scene_W == nullptr) return absl::InvalidArgumentError("LabelQuestions: no scene");
  const CollisionScene& scene = *truth.scene_W;
  LabelStats stats;
  std::vector<QuestionLabels> out;
  auto mesh_of = [&](int64_t id) -> const CollisionMesh* {
    const auto it = truth.meshes_O.find(static_cast<uint64_t>(id));
    return it == truth.meshes_O.end() ? nullptr : it->second.get();
  };

  for (const planning::PoseQuestion& q : log.pose_questions) {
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
  SCN_ASSIGN_OR_RETURN(planning::QueryLog log,
                       planning::ReadQueryLog(dir + "/" + planning::kQuestionsFile));
  LabelStats stats;
  SCN_ASSIGN_OR_RETURN(std::vector<QuestionLabels> labels,
                       LabelQuestions(log, truth, links, &stats));
  SCN_RETURN_IF_ERROR(WriteLabels(dir + "/" + planning::kLabelsFile, labels));
  return stats;
}

}  // namespace scn::benchmarks
