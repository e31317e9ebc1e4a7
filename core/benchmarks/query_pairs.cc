#include "core/benchmarks/query_pairs.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "core/geometry/pose_rows.h"
#include "core/world/dataset.h"

namespace scn::benchmarks {
namespace fs = std::filesystem;

absl::StatusOr<std::vector<PairSample>> QueryPairs(const planning::QueryLog& questions,
                                                   const planning::QueryLog& labels,
                                                   uint64_t first_index,
                                                   QueryPairStats* stats_out) {
  if (!questions.has_X_BM) {
    return absl::FailedPreconditionError(
        "QueryPairs: the log records no model frame X_BM (recorded before it was written)");
  }
  const Pose X_MB = questions.X_BM.inverse();
  std::map<uint64_t, const planning::QuestionLabels*> label_of;
  for (const planning::QuestionLabels& l : labels.labels) label_of[l.question_id] = &l;
  std::map<uint64_t, const planning::SceneRecord*> scene_of;
  for (const planning::SceneRecord& s : questions.scenes) scene_of[s.scene_id] = &s;
  std::map<uint64_t, const planning::ObjectRecord*> object_of;
  for (const planning::ObjectRecord& o : questions.objects) object_of[o.object_id] = &o;

  QueryPairStats stats;
  stats.configuration_questions = static_cast<int64_t>(questions.config_questions.size());
  std::vector<PairSample> pairs;
  for (const planning::PoseQuestion& q : questions.pose_questions) {
    const auto l = label_of.find(q.question_id);
    const auto s = scene_of.find(q.scene_id);
    const auto o = object_of.find(q.object_id);
    if (l == label_of.end() || s == scene_of.end() || o == object_of.end()) {
      ++stats.unlabelled;
      continue;
    }
    const size_t m = q.index.size();
    if (l->second->labels.size() != m) {
      return absl::DataLossError(absl::StrCat("QueryPairs: question ", q.question_id, " has ", m,
                                              " items, its labels ", l->second->labels.size()));
    }
    PairSample pair;
    pair.pair_index = first_index + pairs.size();
    pair.seed = q.question_id;
    pair.object_category = q.object_id == 0 ? ShapeCategory::kRobot : ShapeCategory::kUser;
    pair.object_name = absl::StrCat("query-", q.question_id, "-object-", q.object_id);
    const std::vector<float>& scene_B = s->second->cloud_B;
    pair.scene_cloud_M.resize(static_cast<Eigen::Index>(scene_B.size() / 3), 3);
    for (Eigen::Index i = 0; i < pair.scene_cloud_M.rows(); ++i) {
      const Vec3 p_B(scene_B[3 * i], scene_B[3 * i + 1], scene_B[3 * i + 2]);
      pair.scene_cloud_M.row(i) = (X_MB * p_B).cast<float>().transpose();
    }
    const std::vector<float>& cloud_O = o->second->cloud_O;
    const Eigen::Index k = static_cast<Eigen::Index>(cloud_O.size() / 3);
    Vec3 c_O = Vec3::Zero();
    for (Eigen::Index i = 0; i < k; ++i)
      c_O += Vec3(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]);
    if (k > 0) c_O /= static_cast<double>(k);
    pair.object_cloud_Q.resize(k, 3);
    for (Eigen::Index i = 0; i < k; ++i) {
      pair.object_cloud_Q.row(i) =
          (Vec3(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]) - c_O)
              .cast<float>()
              .transpose();
    }
    const Pose X_OQ{Eigen::Translation3d(c_O)};
    pair.poses.resize(static_cast<Eigen::Index>(m), 7);
    for (size_t j = 0; j < m; ++j) {
      const Pose X_MQ = X_MB * PoseFromRow12(&q.poses_B[12 * j]) * X_OQ;
      const Eigen::Quaterniond r(X_MQ.linear());
      pair.poses.row(static_cast<Eigen::Index>(j)) << static_cast<float>(X_MQ.translation().x()),
          static_cast<float>(X_MQ.translation().y()), static_cast<float>(X_MQ.translation().z()),
          static_cast<float>(r.w()), static_cast<float>(r.x()), static_cast<float>(r.y()),
          static_cast<float>(r.z());
    }
    pair.labels = l->second->labels;
    stats.poses += static_cast<int64_t>(m);
    for (uint8_t v : pair.labels) stats.collisions += v;
    pairs.push_back(std::move(pair));
  }
  stats.pairs = static_cast<int64_t>(pairs.size());
  if (stats_out != nullptr) *stats_out = stats;
  return pairs;
}

absl::StatusOr<std::vector<std::string>> LabelledRecordingDirs(const std::string& in_dir) {
  std::error_code ec;
  std::vector<std::string> dirs;
  for (fs::recursive_directory_iterator it(in_dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (it->path().filename() == planning::kLabelsFile &&
        fs::exists(it->path().parent_path() / planning::kQuestionsFile))
      dirs.push_back(it->path().parent_path().string());
  }
  if (ec) return absl::NotFoundError(absl::StrCat("cannot read ", in_dir, ": ", ec.message()));
  if (dirs.empty()) return absl::NotFoundError(absl::StrCat("no labelled recording under ", in_dir));
  std::sort(dirs.begin(), dirs.end());
  return dirs;
}

absl::StatusOr<QueryPairStats> ConvertRecordings(const std::string& in_dir,
                                                 const std::string& out_dir,
                                                 int pairs_per_shard) {
  if (pairs_per_shard < 1)
    return absl::InvalidArgumentError("ConvertRecordings: pairs_per_shard must be >= 1");
  SCN_ASSIGN_OR_RETURN(const std::vector<std::string> dirs, LabelledRecordingDirs(in_dir));
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return absl::UnavailableError(absl::StrCat("cannot create ", out_dir));

  QueryPairStats total;
  std::vector<PairSample> pending;
  int shard = 0;
  auto flush = [&](bool all) -> absl::Status {
    while (!pending.empty() && (all || static_cast<int>(pending.size()) >= pairs_per_shard)) {
      const size_t n = std::min<size_t>(pending.size(), static_cast<size_t>(pairs_per_shard));
      ShardWriter writer(absl::StrFormat("%s/queries-%05d.scnd", out_dir, shard++));
      for (size_t i = 0; i < n; ++i) writer.Add(pending[i]);
      SCN_RETURN_IF_ERROR(writer.Close());
      pending.erase(pending.begin(), pending.begin() + static_cast<std::ptrdiff_t>(n));
    }
    return absl::OkStatus();
  };
  std::string listing;
  for (const std::string& dir : dirs) {
    SCN_ASSIGN_OR_RETURN(planning::QueryLog questions,
                         planning::ReadQueryLog(dir + "/" + planning::kQuestionsFile));
    SCN_ASSIGN_OR_RETURN(planning::QueryLog labels,
                         planning::ReadQueryLog(dir + "/" + planning::kLabelsFile));
    QueryPairStats stats;
    SCN_ASSIGN_OR_RETURN(std::vector<PairSample> pairs,
                         QueryPairs(questions, labels, static_cast<uint64_t>(total.pairs), &stats));
    total.pairs += stats.pairs;
    total.poses += stats.poses;
    total.collisions += stats.collisions;
    total.unlabelled += stats.unlabelled;
    total.configuration_questions += stats.configuration_questions;
    absl::StrAppend(&listing, listing.empty() ? "" : ", ", "{\"dir\": \"", dir,
                    "\", \"pairs\": ", stats.pairs, "}");
    for (PairSample& p : pairs) pending.push_back(std::move(p));
    SCN_RETURN_IF_ERROR(flush(false));
  }
  SCN_RETURN_IF_ERROR(flush(true));
  std::ofstream(out_dir + "/queries.json")
      << absl::StrFormat(
             "{\"format\": \"scn-query-pairs\", \"pairs\": %d, \"poses\": %d, \"collisions\": %d, "
             "\"unlabelled_pose_questions\": %d, \"configuration_questions_not_converted\": %d, "
             "\"recordings\": [%s]}\n",
             total.pairs, total.poses, total.collisions, total.unlabelled,
             total.configuration_questions, listing);
  return total;
}

}  // namespace scn::benchmarks
