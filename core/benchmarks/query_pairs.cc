#include "core/benchmarks/query_pairs.h"

#include <algorithm>
#include <filesystem>
#include <fstream>
#include <map>
#include <tuple>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "core/geometry/pose_rows.h"
#include "core/robot/kinematics.h"
#include "core/robot/panda_model.h"
#include "core/world/dataset.h"

namespace scn::benchmarks {
namespace fs = std::filesystem;

namespace {

// A recorded scene cloud moved from B into M.
PointCloud SceneInM(const std::vector<float>& scene_B, const Pose& X_MB) {
  PointCloud cloud_M(static_cast<Eigen::Index>(scene_B.size() / 3), 3);
  for (Eigen::Index i = 0; i < cloud_M.rows(); ++i) {
    const Vec3 p_B(scene_B[3 * i], scene_B[3 * i + 1], scene_B[3 * i + 2]);
    cloud_M.row(i) = (X_MB * p_B).cast<float>().transpose();
  }
  return cloud_M;
}

// A cloud (n x 3 floats in its frame O) centred on its centroid: the pair's
// query cloud in Q, and the offset c_O (X_OQ = Translation(c_O)).
PointCloud CentredCloud(const float* cloud_O, Eigen::Index n, Vec3* c_O) {
  Vec3 c = Vec3::Zero();
  for (Eigen::Index i = 0; i < n; ++i) c += Vec3(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]);
  if (n > 0) c /= static_cast<double>(n);
  PointCloud cloud_Q(n, 3);
  for (Eigen::Index i = 0; i < n; ++i) {
    cloud_Q.row(i) =
        (Vec3(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]) - c).cast<float>().transpose();
  }
  *c_O = c;
  return cloud_Q;
}

void SetPoseRow(const Pose& X_MQ, PoseArray* poses, Eigen::Index row) {
  const Eigen::Quaterniond r(X_MQ.linear());
  poses->row(row) << static_cast<float>(X_MQ.translation().x()),
      static_cast<float>(X_MQ.translation().y()), static_cast<float>(X_MQ.translation().z()),
      static_cast<float>(r.w()), static_cast<float>(r.x()), static_cast<float>(r.y()),
      static_cast<float>(r.z());
}

bool InModelVolume(const Vec3& p_M) {
  for (int a = 0; a < 3; ++a) {
    if (!(p_M[a] >= kModelVolumeMin_M[a] && p_M[a] <= kModelVolumeMax_M[a])) return false;
  }
  return true;
}

// Configuration questions: one pair per (scene, link) over every labelled
// configuration asked against that scene, the link's engine cloud as the
// query object at X_MQ = X_MB * X_BL * X_LQ, labelled by its own link label;
// a held object is one more link (its recorded cloud at X_BH * X_HO). A link
// pose outside the model volume is left out (the engine scores it free
// without asking the network). A pair keeps at most max_poses_per_pair
// poses: colliding ones first, up to half, each class evenly strided.
absl::Status AddConfigurationPairs(
    const planning::QueryLog& questions,
    const std::map<uint64_t, const planning::QuestionLabels*>& label_of,
    const std::map<uint64_t, const planning::SceneRecord*>& scene_of,
    const std::map<uint64_t, const planning::ObjectRecord*>& object_of, const Pose& X_MB,
    const QueryPairOptions& options, uint64_t first_index, std::vector<PairSample>* pairs,
    QueryPairStats* stats) {
  // (scene, link slot, held object or -1, kind or -1) -> X_MQ poses and
  // labels. Kind -1 pools every configuration; a kind with extra copies
  // (options.extra_copies) also gets its own group, emitted that many times.
  struct Group {
    std::vector<Pose> X_MQ;
    std::vector<uint8_t> labels;
  };
  std::map<std::tuple<uint64_t, int, int64_t, int>, Group> groups;
  const panda::LinkPointClouds& clouds = *options.link_clouds;
  std::map<int64_t, Vec3> held_centroid_O;
  std::vector<Pose> X_BF(panda::kNumFrames);
  for (const planning::ConfigQuestion& q : questions.config_questions) {
    const auto l = label_of.find(q.question_id);
    if (l == label_of.end() || scene_of.find(q.scene_id) == scene_of.end()) {
      ++stats->unlabelled_configurations;
      continue;
    }
    const planning::QuestionLabels& label = *l->second;
    const size_t m = q.index.size();
    const bool held = q.held_object_id >= 0;
    if (label.labels.size() != m || label.num_links != panda::kNumLearnedLinks + (held ? 1 : 0) ||
        label.link_labels.size() != m * static_cast<size_t>(label.num_links) ||
        q.joints.size() != 7 * m || q.openings.size() != m) {
      return absl::DataLossError(absl::StrCat("QueryPairs: configuration question ",
                                              q.question_id, " disagrees with its labels"));
    }
    if (held && object_of.find(static_cast<uint64_t>(q.held_object_id)) == object_of.end()) {
      ++stats->unlabelled_configurations;
      continue;
    }
    ++stats->converted_configuration_questions;
    for (size_t k = 0; k < m; ++k) {
      panda::ForwardKinematics(&q.joints[7 * k], q.openings[k], X_BF.data());
      Pose X_BQ[panda::kNumLearnedLinks];
      panda::LinkQueryPoses(X_BF.data(), 1, clouds, X_BQ);
      for (int j = 0; j < label.num_links; ++j) {
        Pose X_MQ;
        if (j < panda::kNumLearnedLinks) {
          X_MQ = X_MB * X_BQ[j];
        } else {
          auto c = held_centroid_O.find(q.held_object_id);
          if (c == held_centroid_O.end()) {
            const std::vector<float>& cloud_O =
                object_of.at(static_cast<uint64_t>(q.held_object_id))->cloud_O;
            Vec3 c_O;
            CentredCloud(cloud_O.data(), static_cast<Eigen::Index>(cloud_O.size() / 3), &c_O);
            c = held_centroid_O.emplace(q.held_object_id, c_O).first;
          }
          X_MQ = X_MB * X_BF[static_cast<int>(panda::Frame::kHand)] * q.X_HO *
                 Pose(Eigen::Translation3d(c->second));
        }
        if (!InModelVolume(X_MQ.translation())) continue;
        const int64_t held_key = j < panda::kNumLearnedLinks ? -1 : q.held_object_id;
        const uint8_t y = label.link_labels[k * label.num_links + j];
        Group& g = groups[{q.scene_id, j, held_key, -1}];
        g.X_MQ.push_back(X_MQ);
        g.labels.push_back(y);
        const int kind = k < q.kinds.size() ? q.kinds[k] : 0;
        if (kind < planning::kNumQuestionKinds && options.extra_copies[kind] > 0) {
          Group& e = groups[{q.scene_id, j, held_key, kind}];
          e.X_MQ.push_back(X_MQ);
          e.labels.push_back(y);
        }
      }
    }
  }
  const size_t cap = static_cast<size_t>(std::max(1, options.max_poses_per_pair));
  for (const auto& [key, g] : groups) {
    const auto& [scene_id, slot, held_id, kind] = key;
    const int copies = kind < 0 ? 1 : options.extra_copies[static_cast<size_t>(kind)];
    std::vector<size_t> positive, negative;
    for (size_t i = 0; i < g.labels.size(); ++i) (g.labels[i] ? positive : negative).push_back(i);
    auto strided = [](const std::vector<size_t>& from, size_t n) {
      std::vector<size_t> out;
      for (size_t i = 0; i < n; ++i) out.push_back(from[i * from.size() / n]);
      return out;
    };
    const size_t n_pos = std::min(positive.size(), std::max(cap / 2, cap - std::min(cap, negative.size())));
    const size_t n_neg = std::min(negative.size(), cap - n_pos);
    std::vector<size_t> keep = strided(positive, n_pos);
    for (size_t i : strided(negative, n_neg)) keep.push_back(i);
    std::sort(keep.begin(), keep.end());

    PairSample pair;
    pair.pair_index = first_index + pairs->size();
    pair.seed = scene_id;
    pair.object_category = slot < panda::kNumLearnedLinks ? ShapeCategory::kRobot : ShapeCategory::kUser;
    pair.scene_cloud_M = SceneInM(scene_of.at(scene_id)->cloud_B, X_MB);
    if (slot < panda::kNumLearnedLinks) {
      const PointCloud& points_L = clouds[static_cast<size_t>(slot)].points_L;
      pair.object_name = absl::StrCat("query-scene-", scene_id, "-",
                                      panda::LinkName(panda::kLearnedLinks[slot]));
      pair.object_cloud_Q = points_L;
      pair.object_cloud_Q.rowwise() -=
          clouds[static_cast<size_t>(slot)].centroid_L.cast<float>().transpose();
    } else {
      const std::vector<float>& cloud_O = object_of.at(static_cast<uint64_t>(held_id))->cloud_O;
      Vec3 c_O;
      pair.object_cloud_Q =
          CentredCloud(cloud_O.data(), static_cast<Eigen::Index>(cloud_O.size() / 3), &c_O);
      pair.object_name = absl::StrCat("query-scene-", scene_id, "-held-object-", held_id);
    }
    pair.poses.resize(static_cast<Eigen::Index>(keep.size()), 7);
    pair.labels.resize(keep.size());
    for (size_t i = 0; i < keep.size(); ++i) {
      SetPoseRow(g.X_MQ[keep[i]], &pair.poses, static_cast<Eigen::Index>(i));
      pair.labels[i] = g.labels[keep[i]];
    }
    if (kind < 0) {  // the recorded items, counted once; copies only add pairs
      for (uint8_t v : pair.labels) stats->collisions += v;
      stats->poses += static_cast<int64_t>(keep.size());
      ++stats->configuration_pairs;
    } else {
      absl::StrAppend(&pair.object_name, "-",
                      planning::QuestionKindName(static_cast<planning::QuestionKind>(kind)));
    }
    for (int c = 0; c < copies; ++c) {
      PairSample copy = pair;
      copy.pair_index = first_index + pairs->size();
      pairs->push_back(std::move(copy));
      if (kind >= 0) ++stats->extra_pairs;
    }
  }
  return absl::OkStatus();
}

}  // namespace

absl::StatusOr<std::vector<PairSample>> QueryPairs(const planning::QueryLog& questions,
                                                   const planning::QueryLog& labels,
                                                   uint64_t first_index,
                                                   QueryPairStats* stats_out,
                                                   const QueryPairOptions& options) {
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
  if (options.link_clouds == nullptr) {
    stats.configuration_questions = static_cast<int64_t>(questions.config_questions.size());
  }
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
    pair.scene_cloud_M = SceneInM(s->second->cloud_B, X_MB);
    const std::vector<float>& cloud_O = o->second->cloud_O;
    Vec3 c_O;
    pair.object_cloud_Q =
        CentredCloud(cloud_O.data(), static_cast<Eigen::Index>(cloud_O.size() / 3), &c_O);
    const Pose X_OQ{Eigen::Translation3d(c_O)};
    pair.poses.resize(static_cast<Eigen::Index>(m), 7);
    for (size_t j = 0; j < m; ++j) {
      SetPoseRow(X_MB * PoseFromRow12(&q.poses_B[12 * j]) * X_OQ, &pair.poses,
                 static_cast<Eigen::Index>(j));
    }
    pair.labels = l->second->labels;
    stats.poses += static_cast<int64_t>(m);
    for (uint8_t v : pair.labels) stats.collisions += v;
    // Copies of the items of a weighted kind, after the whole question.
    std::vector<PairSample> extra;
    for (int kind = 0; kind < planning::kNumQuestionKinds; ++kind) {
      const int copies = options.extra_copies[static_cast<size_t>(kind)];
      if (copies <= 0 || q.kinds.size() != m) continue;
      std::vector<Eigen::Index> rows;
      for (size_t j = 0; j < m; ++j)
        if (q.kinds[j] == kind) rows.push_back(static_cast<Eigen::Index>(j));
      if (rows.empty()) continue;
      PairSample only = pair;
      only.object_name = absl::StrCat(pair.object_name, "-",
                                      planning::QuestionKindName(static_cast<planning::QuestionKind>(kind)));
      only.poses.resize(static_cast<Eigen::Index>(rows.size()), 7);
      only.labels.resize(rows.size());
      for (size_t i = 0; i < rows.size(); ++i) {
        only.poses.row(static_cast<Eigen::Index>(i)) = pair.poses.row(rows[i]);
        only.labels[i] = pair.labels[static_cast<size_t>(rows[i])];
      }
      for (int c = 0; c < copies; ++c) extra.push_back(only);
    }
    pairs.push_back(std::move(pair));
    for (PairSample& e : extra) {
      e.pair_index = first_index + pairs.size();
      pairs.push_back(std::move(e));
      ++stats.extra_pairs;
    }
  }
  if (options.link_clouds != nullptr) {
    SCN_RETURN_IF_ERROR(AddConfigurationPairs(questions, label_of, scene_of, object_of, X_MB,
                                              options, first_index, &pairs, &stats));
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

absl::StatusOr<QueryPairStats> ConvertRecordings(
    const std::string& in_dir, const std::string& out_dir, int pairs_per_shard,
    const std::array<int, planning::kNumQuestionKinds>& extra_copies) {
  if (pairs_per_shard < 1)
    return absl::InvalidArgumentError("ConvertRecordings: pairs_per_shard must be >= 1");
  for (int c : extra_copies)
    if (c < 0 || c > 16)
      return absl::InvalidArgumentError("ConvertRecordings: extra copies must be in [0, 16]");
  SCN_ASSIGN_OR_RETURN(const std::vector<std::string> dirs, LabelledRecordingDirs(in_dir));
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return absl::UnavailableError(absl::StrCat("cannot create ", out_dir));

  SCN_ASSIGN_OR_RETURN(const panda::LinkPointClouds clouds,
                       panda::SampleLinkPointClouds(panda::LinkCollisionModel::BuiltIn()));
  QueryPairOptions options;
  options.link_clouds = &clouds;
  options.extra_copies = extra_copies;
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
                         QueryPairs(questions, labels, static_cast<uint64_t>(total.pairs), &stats, options));
    total.pairs += stats.pairs;
    total.poses += stats.poses;
    total.collisions += stats.collisions;
    total.unlabelled += stats.unlabelled;
    total.configuration_questions += stats.configuration_questions;
    total.converted_configuration_questions += stats.converted_configuration_questions;
    total.unlabelled_configurations += stats.unlabelled_configurations;
    total.configuration_pairs += stats.configuration_pairs;
    total.extra_pairs += stats.extra_pairs;
    absl::StrAppend(&listing, listing.empty() ? "" : ", ", "{\"dir\": \"", dir,
                    "\", \"pairs\": ", stats.pairs, "}");
    for (PairSample& p : pairs) pending.push_back(std::move(p));
    SCN_RETURN_IF_ERROR(flush(false));
  }
  SCN_RETURN_IF_ERROR(flush(true));
  std::ofstream(out_dir + "/queries.json")
      << absl::StrFormat(
             "{\"format\": \"scn-query-pairs\", \"pairs\": %d, \"poses\": %d, \"collisions\": %d, "
             "\"unlabelled_pose_questions\": %d, \"configuration_questions\": %d, "
             "\"unlabelled_configuration_questions\": %d, \"configuration_pairs\": %d, "
             "\"extra_pairs\": %d, \"recordings\": [%s]}\n",
             total.pairs, total.poses, total.collisions, total.unlabelled,
             total.converted_configuration_questions, total.unlabelled_configurations,
             total.configuration_pairs, total.extra_pairs, listing);
  return total;
}

}  // namespace scn::benchmarks
