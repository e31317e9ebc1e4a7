// Hand-made recordings with known answers and labels: the report's
// accuracy, false-free rate and collision rate per method and kind.
#include "core/benchmarks/query_report.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "core/benchmarks/query_labels.h"

namespace scn::benchmarks {
namespace {

namespace fs = std::filesystem;
using planning::QuestionKind;
using planning::RecordType;

void WriteRecording(const std::string& dir, const std::string& info,
                    const std::vector<planning::PoseQuestion>& poses,
                    const std::vector<planning::ConfigQuestion>& configs,
                    const std::vector<planning::QuestionLabels>& labels) {
  fs::create_directories(dir);
  auto w = planning::QueryLogWriter::Create(dir + "/" + planning::kQuestionsFile);
  ASSERT_TRUE(w.ok()) << w.status();
  if (!info.empty()) {
    ASSERT_TRUE((*w)->Append(RecordType::kInfo, info).ok());
  }
  for (const auto& q : poses)
    ASSERT_TRUE((*w)->Append(RecordType::kPoseQuestion, planning::EncodePoseQuestion(q)).ok());
  for (const auto& q : configs)
    ASSERT_TRUE((*w)->Append(RecordType::kConfigQuestion, planning::EncodeConfigQuestion(q)).ok());
  ASSERT_TRUE((*w)->Close().ok());
  ASSERT_TRUE(WriteLabels(dir + "/" + planning::kLabelsFile, labels).ok());
}

planning::PoseQuestion Poses(uint64_t id, std::vector<uint8_t> kinds, std::vector<float> p) {
  planning::PoseQuestion q;
  q.question_id = id;
  q.num_asked = p.size();
  for (size_t i = 0; i < p.size(); ++i) q.index.push_back(static_cast<uint32_t>(i));
  q.kinds = std::move(kinds);
  q.poses_B.assign(12 * p.size(), 0.0f);
  q.out_of_volume.assign(p.size(), 0);
  q.probabilities = std::move(p);
  return q;
}

planning::ConfigQuestion Configs(uint64_t id, uint8_t kind, std::vector<float> p) {
  planning::ConfigQuestion q;
  q.question_id = id;
  q.num_asked = p.size();
  for (size_t i = 0; i < p.size(); ++i) q.index.push_back(static_cast<uint32_t>(i));
  q.kinds.assign(p.size(), kind);
  q.joints.assign(7 * p.size(), 0.0);
  q.openings.assign(p.size(), 0.04);
  q.out_of_volume.assign(p.size(), 0);
  q.self_collides.assign(p.size(), 0);
  q.within_limits.assign(p.size(), 1);
  q.probabilities = std::move(p);
  return q;
}

const QueryReportRow* Find(const QueryReport& r, const std::string& method, QuestionKind kind,
                           const std::string& link = "") {
  for (const QueryReportRow& row : r.rows)
    if (row.method == method && row.kind == kind && row.link == link) return &row;
  return nullptr;
}

TEST(QueryReport, KnownAnswersGiveTheirAccuracyAndFalseFreeRatePerKind) {
  const std::string root = ::testing::TempDir() + "/query_report_test";
  fs::remove_all(root);
  const uint8_t kGrasp = static_cast<uint8_t>(QuestionKind::kGripperAtGrasp);
  const uint8_t kApproach = static_cast<uint8_t>(QuestionKind::kGripperApproach);
  const uint8_t kMppi = static_cast<uint8_t>(QuestionKind::kMppiRollouts);

  // learned, scene 0, scorer threshold 0.4 in the log.
  // Question 0: gripper at grasp (items 0, 2, 4) and approach (1, 3, 5):
  //   grasp:    0.9 y1 (tp), 0.1 y1 (fn: free, collides), 0.2 y0 (tn)
  //   approach: 0.3 y0 (tn), 0.45 y0 (fp at 0.4), 0.55 y1 (tp)
  // Question 1: 3 MPPI configurations labelled per link (2 links): any link.
  //   p 0.1 links {0,1} -> 1 (fn); 0.8 links {0,0} -> 0 (fp); 0.05 {0,0} -> 0 (tn).
  // Question 2: unlabelled (late): 2 grasp items.
  {
    planning::QuestionLabels l0{0, {1, 0, 1, 0, 0, 1}, 0, {}};
    planning::QuestionLabels l1{1, {1, 0, 0}, 2, {0, 1, 0, 0, 0, 0}};
    WriteRecording(root + "/learned-default/scene-0",
                   R"({"format": "scn-query-log", "threshold": 0.4})",
                   {Poses(0, {kGrasp, kApproach, kGrasp, kApproach, kGrasp, kApproach},
                          {0.9f, 0.3f, 0.1f, 0.45f, 0.2f, 0.55f}),
                    Poses(2, {kGrasp, kGrasp}, {0.9f, 0.9f})},
                   {Configs(1, kMppi, {0.1f, 0.8f, 0.05f})}, {l0, l1});
  }
  // learned, scene 1, no info record: 0.5 by default. Grasp: 0.6 y0 fp, 0.3 y0 tn.
  WriteRecording(root + "/learned-default/scene-1", "", {Poses(0, {kGrasp, kGrasp}, {0.6f, 0.3f})},
                 {}, {planning::QuestionLabels{0, {0, 0}, 0, {}}});
  // mc-fcl: every grasp answer right.
  WriteRecording(root + "/mc-fcl-default/scene-0", R"({"threshold": 0.5})",
                 {Poses(0, {kGrasp, kGrasp, kGrasp}, {1.0f, 0.0f, 0.0f})}, {},
                 {planning::QuestionLabels{0, {1, 0, 0}, 0, {}}});

  const absl::StatusOr<QueryReport> report = ReportQueries(root);
  ASSERT_TRUE(report.ok()) << report.status();
  EXPECT_EQ(report->recordings.size(), 3u);

  // learned grasp: scene 0 tp, fn, tn (at 0.4) + scene 1 fp, tn (at 0.5).
  const QueryReportRow* g = Find(*report, "learned-default", QuestionKind::kGripperAtGrasp);
  ASSERT_NE(g, nullptr);
  EXPECT_EQ(g->metrics.count, 5);
  EXPECT_EQ(g->unlabelled, 2);
  EXPECT_EQ(g->recordings, 2);
  EXPECT_EQ(g->metrics.tp, 1);
  EXPECT_EQ(g->metrics.fn, 1);
  EXPECT_EQ(g->metrics.tn, 2);
  EXPECT_EQ(g->metrics.fp, 1);
  EXPECT_DOUBLE_EQ(g->metrics.accuracy, 3.0 / 5);
  EXPECT_DOUBLE_EQ(g->false_free_rate, 1.0 / 3);
  EXPECT_DOUBLE_EQ(g->collision_rate, 2.0 / 5);
  EXPECT_DOUBLE_EQ(g->metrics.precision, 0.5);
  EXPECT_DOUBLE_EQ(g->metrics.recall, 0.5);
  EXPECT_TRUE(g->mixed_thresholds);
  EXPECT_EQ(g->threshold_source, "default+log");
  // AP over the pooled scores: 0.9 y1, 0.6 y0, 0.3 y0, 0.2 y0, 0.1 y1 -> (1 + 2/5) / 2.
  EXPECT_NEAR(g->metrics.average_precision, 0.7, 1e-12);

  const QueryReportRow* a = Find(*report, "learned-default", QuestionKind::kGripperApproach);
  ASSERT_NE(a, nullptr);
  EXPECT_EQ(a->metrics.count, 3);
  EXPECT_DOUBLE_EQ(a->metrics.accuracy, 2.0 / 3);
  EXPECT_DOUBLE_EQ(a->false_free_rate, 0.0);
  EXPECT_DOUBLE_EQ(a->threshold, 0.4);
  EXPECT_EQ(a->threshold_source, "log");

  // MPPI configurations: judged per configuration, labels from the links.
  const QueryReportRow* r = Find(*report, "learned-default", QuestionKind::kMppiRollouts);
  ASSERT_NE(r, nullptr);
  EXPECT_EQ(r->metrics.count, 3);
  EXPECT_EQ(r->metrics.positives, 1);
  EXPECT_DOUBLE_EQ(r->metrics.accuracy, 1.0 / 3);
  EXPECT_DOUBLE_EQ(r->false_free_rate, 0.5);

  const QueryReportRow* f = Find(*report, "mc-fcl-default", QuestionKind::kGripperAtGrasp);
  ASSERT_NE(f, nullptr);
  EXPECT_DOUBLE_EQ(f->metrics.accuracy, 1.0);
  EXPECT_DOUBLE_EQ(f->false_free_rate, 0.0);
  EXPECT_DOUBLE_EQ(f->metrics.average_precision, 1.0);
  EXPECT_EQ(Find(*report, "mc-fcl-default", QuestionKind::kMppiRollouts), nullptr);

  // A flag threshold replaces the logs': at 0.05 every grasp answer but 0.0 collides.
  QueryReportOptions flag;
  flag.threshold = 0.05;
  const absl::StatusOr<QueryReport> at_flag = ReportQueries(root, flag);
  ASSERT_TRUE(at_flag.ok()) << at_flag.status();
  const QueryReportRow* gf = Find(*at_flag, "learned-default", QuestionKind::kGripperAtGrasp);
  ASSERT_NE(gf, nullptr);
  EXPECT_EQ(gf->threshold_source, "flag");
  EXPECT_FALSE(gf->mixed_thresholds);
  EXPECT_EQ(gf->metrics.fn, 0);
  EXPECT_DOUBLE_EQ(gf->false_free_rate, 0.0);

  // The same numbers in both outputs.
  const std::string md = QueryReportMarkdown(*report);
  EXPECT_NE(md.find("| learned-default | gripper_at_grasp | 5 | 0.400 | 0.600 | 0.333 |"),
            std::string::npos)
      << md;
  const std::string json = QueryReportJson(*report);
  EXPECT_NE(json.find("\"false_free_rate\": 0.5"), std::string::npos) << json;
}

// Configuration questions carrying per-link answers (a rescored recording)
// get a row per link beside the whole items' row: each link's answer
// against its own label.
TEST(QueryReport, PerLinkAnswersGiveARowPerLink) {
  const uint8_t kArm = static_cast<uint8_t>(QuestionKind::kArmAtGrasp);
  LabelledRecording rec;
  rec.method = "learned-default";
  rec.dir = "in-memory";
  rec.questions.info_json = R"({"threshold": 0.5})";
  // Two configurations, two links. Configuration 0: link1 0.2 (label 0),
  // link2 0.9 (label 0: a false collision); configuration 1: link1 0.7
  // (label 1), link2 0.1 (label 0).
  planning::ConfigQuestion q = Configs(0, kArm, {0.9f, 0.7f});
  q.num_links = 2;
  q.link_probabilities = {0.2f, 0.9f, 0.7f, 0.1f};
  rec.questions.config_questions.push_back(q);
  rec.labels.labels.push_back(planning::QuestionLabels{0, {0, 1}, 2, {0, 0, 1, 0}});
  const absl::StatusOr<QueryReport> report = ScoreRecordings({rec});
  ASSERT_TRUE(report.ok()) << report.status();
  ASSERT_EQ(report->rows.size(), 3u);
  EXPECT_TRUE(report->rows[0].link.empty());  // the whole items first
  const QueryReportRow* whole = Find(*report, "learned-default", QuestionKind::kArmAtGrasp);
  ASSERT_NE(whole, nullptr);
  EXPECT_EQ(whole->metrics.fp, 1);
  EXPECT_EQ(whole->metrics.tp, 1);
  const QueryReportRow* l1 = Find(*report, "learned-default", QuestionKind::kArmAtGrasp, "link1");
  const QueryReportRow* l2 = Find(*report, "learned-default", QuestionKind::kArmAtGrasp, "link2");
  ASSERT_NE(l1, nullptr);
  ASSERT_NE(l2, nullptr);
  EXPECT_DOUBLE_EQ(l1->metrics.accuracy, 1.0);
  EXPECT_EQ(l2->metrics.fp, 1);
  EXPECT_EQ(l2->metrics.positives, 0);
  EXPECT_NE(QueryReportMarkdown(*report).find("| arm_at_grasp: link2 | 2 |"), std::string::npos);
}

TEST(QueryReport, ALabelCountThatDisagreesIsDataLoss) {
  const std::string root = ::testing::TempDir() + "/query_report_bad";
  fs::remove_all(root);
  WriteRecording(root + "/learned-default/scene-0", "", {Poses(0, {1, 1}, {0.6f, 0.3f})}, {},
                 {planning::QuestionLabels{0, {0}, 0, {}}});
  EXPECT_EQ(ReportQueries(root).status().code(), absl::StatusCode::kDataLoss);
  EXPECT_EQ(ReportQueries(root + "/none").status().code(), absl::StatusCode::kNotFound);
}

}  // namespace
}  // namespace scn::benchmarks
