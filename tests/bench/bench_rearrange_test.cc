// scn_bench_rearrange over the real processes (one tiny scene with the
// point-distance checker), and its result tables and chart on hand-made
// results.
#include <gtest/gtest.h>

#include <fstream>
#include <regex>
#include <sstream>

#include "bench/rearrange/rearrange_results.h"
#include "core/common/bar_chart.h"
#include "core/common/child_process.h"
#include "core/planning/query_log.h"
#include "nlohmann/json.hpp"

namespace scn::planner {
namespace {

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

TEST(BenchRearrange, RunsTheThreeProcessesAndReportsGroundTruth) {
  const std::string out = ::testing::TempDir() + "/bench_rearrange_e2e";
  auto bench = ChildProcess::Start(
      {SCN_BENCH_REARRANGE_BIN, "--scenes", "1", "--objects-per-scene", "2", "--checkers",
       "point-distance", "--seed", "4", "--episode-time-limit", "120", "--out", out,
       "--server-arg=--robot-points-per-link=64", "--server-arg=--pd-clearance=0.003",
       "--planner-arg=--rollouts=40", "--planner-arg=--horizon=20",
       "--planner-arg=--checks-per-segment=3", "--record-queries", out + "/queries"},
      ::testing::TempDir() + "/bench_rearrange_e2e.log");
  ASSERT_TRUE(bench.ok()) << bench.status();
  auto code = (*bench)->Wait(std::chrono::seconds(240));
  ASSERT_TRUE(code.ok()) << (*bench)->LogTail();
  ASSERT_EQ(*code, 0) << (*bench)->LogTail();

  const nlohmann::json j = nlohmann::json::parse(Slurp(out + "/rearrange.json"));
  ASSERT_EQ(j["methods"].size(), 1u);
  const auto& m = j["methods"][0];
  EXPECT_EQ(m["checker"], "point-distance");
  ASSERT_EQ(m["episodes"].size(), 1u);
  const auto& e = m["episodes"][0];
  EXPECT_EQ(e["objects"], 2);
  EXPECT_EQ(e["planner_exit"], 0) << e.dump();
  EXPECT_EQ(e["outcome"], "done") << e.dump();
  EXPECT_LE(e["grasps_succeeded"].get<int>(), e["grasps_attempted"].get<int>());
  EXPECT_LE(e["placements_succeeded"].get<int>(), e["grasps_succeeded"].get<int>());
  EXPECT_GT(e["policy_calls"].get<int>(), 0);
  EXPECT_GT(e["wall_s"].get<double>(), 0);
  // Every counted contact is listed.
  int counted = 0;
  for (const auto& [type, n] : e["collisions"].items()) counted += n.get<int>();
  EXPECT_EQ(static_cast<size_t>(counted), e["collision_list"].size());
  // ... and attributed to a planner command, every one of them.
  int attributed = 0;
  for (const auto& [purpose, n] : e["contacts_by_purpose"].items()) attributed += n.get<int>();
  EXPECT_EQ(attributed, counted);
  // The per-episode planner report is kept beside the results.
  EXPECT_FALSE(Slurp(out + "/point-distance-default/scene-0/report.json").empty());
  EXPECT_NE(Slurp(out + "/rearrange.md").find("| point-distance/default | 2 |"),
            std::string::npos);
  EXPECT_EQ(Slurp(out + "/rearrange.png").substr(1, 3), "PNG");

  // --record-queries: the episode's questions, each labelled against the
  // world it was asked about (the start, then the driver's world after each
  // gripper command).
  const std::string rec = out + "/queries/point-distance-default/scene-0";
  auto questions = planning::ReadQueryLog(rec + "/questions.scnq");
  ASSERT_TRUE(questions.ok()) << questions.status();
  EXPECT_TRUE(questions->has_X_BM);
  EXPECT_FALSE(questions->scene_notes.empty());
  EXPECT_EQ(questions->scene_notes.size(), questions->scenes.size());
  const nlohmann::json stats = nlohmann::json::parse(Slurp(rec + "/label_stats.json"));
  auto labels = planning::ReadQueryLog(rec + "/labels.scnq");
  ASSERT_TRUE(labels.ok()) << labels.status();
  EXPECT_GT(stats["questions"].get<int>(), 0) << stats.dump();
  EXPECT_EQ(static_cast<int>(labels->labels.size()), stats["questions"].get<int>());
  EXPECT_FALSE(stats["history_mismatch"].get<bool>()) << stats.dump();
  if (e["grasps_attempted"].get<int>() > 0) {
    ASSERT_FALSE(questions->events.empty());
    // The first gripper command is the first grasp's close (the fingers
    // start open); a grasp is followed by an open (after a miss, or the
    // release) unless the episode ended on it.
    EXPECT_EQ(questions->events[0].name, planning::kEventGripperClose);
    EXPECT_GT(stats["worlds"].get<int>(), 1) << stats.dump();
    int after_first_close = 0;
    for (const planning::QuestionLabels& l : labels->labels)
      after_first_close += l.question_id >= questions->events[0].before_question_id;
    EXPECT_GT(after_first_close, 0) << stats.dump();
  }
}

// --protocol given-grasps (simulation only): the planner takes the
// simulator's masks and true-mesh grasps, and the run says so.
TEST(BenchRearrange, GivenGraspsProtocolRunsAndIsMarkedSimulationOnly) {
  const std::string out = ::testing::TempDir() + "/bench_rearrange_given";
  auto bench = ChildProcess::Start(
      {SCN_BENCH_REARRANGE_BIN, "--scenes", "1", "--objects-per-scene", "2", "--checkers",
       "point-distance", "--seed", "4", "--episode-time-limit", "120", "--out", out,
       "--protocol", "given-grasps", "--server-arg=--robot-points-per-link=64",
       "--server-arg=--pd-clearance=0.003", "--planner-arg=--rollouts=40",
       "--planner-arg=--horizon=20", "--planner-arg=--checks-per-segment=3"},
      ::testing::TempDir() + "/bench_rearrange_given.log");
  ASSERT_TRUE(bench.ok()) << bench.status();
  auto code = (*bench)->Wait(std::chrono::seconds(240));
  ASSERT_TRUE(code.ok()) << (*bench)->LogTail();
  ASSERT_EQ(*code, 0) << (*bench)->LogTail();

  const nlohmann::json j = nlohmann::json::parse(Slurp(out + "/rearrange.json"));
  EXPECT_EQ(j["protocol"], "given-grasps");
  const auto& e = j["methods"][0]["episodes"][0];
  EXPECT_EQ(e["planner_exit"], 0) << e.dump();
  EXPECT_EQ(e["outcome"], "done") << e.dump();
  // An object is moved once: the masks name it, so a placed one is not taken again.
  EXPECT_LE(e["placements_succeeded"].get<int>(), e["objects"].get<int>()) << e.dump();
  EXPECT_NE(Slurp(out + "/rearrange.md").find("(given-grasps protocol, simulation only)"),
            std::string::npos);
  // The planner perceived from the masks and was handed grasps on the true
  // meshes, which its checker then judged.
  const std::string log = Slurp(out + "/point-distance-default/scene-0/planner.log");
  EXPECT_NE(log.find("protocol given-grasps (SIMULATION ONLY)"), std::string::npos) << log;
  std::smatch m;
  ASSERT_TRUE(std::regex_search(
      log, m, std::regex(R"((\d+) objects from masks, (\d+) grasps)")))
      << log;
  EXPECT_GT(std::stoi(m[1]), 0) << m[0];
  EXPECT_GT(std::stoi(m[2]), 0) << m[0];
}

TEST(BenchRearrange, BadArgumentsExitWithAMessage) {
  auto bench = ChildProcess::Start(
      {SCN_BENCH_REARRANGE_BIN, "--variants", "fastest", "--checkers", "point-distance"},
      ::testing::TempDir() + "/bench_rearrange_bad.log");
  ASSERT_TRUE(bench.ok());
  auto code = (*bench)->Wait(std::chrono::seconds(30));
  ASSERT_TRUE(code.ok());
  EXPECT_EQ(*code, 2);
  EXPECT_NE((*bench)->LogTail().find("unknown MPPI variant"), std::string::npos);
}

TEST(RearrangeResults, SumsPerMethodAndTables) {
  RearrangeRun run;
  run.scenes = 2;
  run.objects_per_scene = 3;
  MethodSummary m;
  m.method = {"learned", "default"};
  EpisodeResult a, b;
  a.objects = b.objects = 3;
  a.grasps_succeeded = 3;
  b.grasps_succeeded = 1;
  a.placements_succeeded = 2;
  a.collisions["ROBOT_OBJECT"] = 2;
  a.max_depth_m["ROBOT_OBJECT"] = 0.004;
  b.collisions["ROBOT_OBJECT"] = 1;
  b.max_depth_m["ROBOT_OBJECT"] = 0.012;
  a.wall_s = 60;
  b.wall_s = 120;
  a.mppi_call_median_s = 0.2;
  b.mppi_call_median_s = 0.4;
  m.episodes = {a, b};
  run.methods = {m};
  EXPECT_EQ(m.Sum(&EpisodeResult::grasps_succeeded), 4);
  EXPECT_EQ(m.Collisions("ROBOT_OBJECT"), 3);
  EXPECT_DOUBLE_EQ(m.MaxDepth("ROBOT_OBJECT"), 0.012);
  EXPECT_EQ(m.Collisions("SELF"), 0);
  EXPECT_DOUBLE_EQ(m.MedianMppiCall(), 0.4);
  const std::string md = RearrangeMarkdown(run);
  EXPECT_NE(md.find("| learned/default | 6 | 4 | 2 | 3 (12.0 mm) |"), std::string::npos) << md;
  EXPECT_NE(md.find("3.0 min"), std::string::npos) << md;

  BarChartOptions o;
  o.series = {"a", "b"};
  o.columns = 2;
  const RgbImage im = RenderBarChart({{"x", {1, 2}}, {"y", {0, 5}}, {"z", {3, 3}}}, o);
  EXPECT_EQ(im.width, 2 * o.panel_width);
  EXPECT_GT(im.height, 2 * o.panel_height);  // two rows of panels, the title and legend
}

TEST(RearrangeResults, ContactsGoToTheCommandRunningWhenTheyBegan) {
  const std::vector<IssuedCommand> commands = {
      {0.0, "reach"}, {1.5, "approach"}, {2.0, "close"}, {2.0, "lift"}, {3.0, ""}};
  EXPECT_EQ(PurposeAt(commands, -0.1), "before the first command");
  EXPECT_EQ(PurposeAt(commands, 0.0), "reach");
  EXPECT_EQ(PurposeAt(commands, 1.49), "reach");
  EXPECT_EQ(PurposeAt(commands, 1.5), "approach");
  EXPECT_EQ(PurposeAt(commands, 2.0), "lift");  // the later of two issued at once
  EXPECT_EQ(PurposeAt(commands, 9.0), "unnamed");
  EXPECT_EQ(PurposeAt({}, 1.0), "before the first command");

  RearrangeRun run;
  MethodSummary m;
  m.method = {"learned", "default"};
  EpisodeResult a, b;
  a.contacts_by_purpose = {{"approach", 3}, {"reach", 1}};
  a.deep_contacts_by_purpose = {{"approach", 2}};
  b.contacts_by_purpose = {{"approach", 1}, {"lift", 2}};
  m.episodes = {a, b};
  run.methods = {m};
  EXPECT_EQ(m.ContactsByPurpose(false).at("approach"), 4);
  EXPECT_EQ(m.ContactsByPurpose(true).count("lift"), 0u);
  const std::string md = RearrangeMarkdown(run);
  EXPECT_NE(md.find("- learned/default: approach 4 (2), lift 2 (0), reach 1 (0)"),
            std::string::npos)
      << md;
}

// Where objects were lost comes from the transitions' causes, whatever
// their prose says.
TEST(RearrangeResults, ThePlannerReportsLossesAreCountedByCause) {
  using planning::PolicyState;
  using planning::TransitionCause;
  EpisodeReport report;
  report.outcome = "time limit";
  report.wall_s = 42.5;
  report.perception_s = 3.25;
  report.policy_calls = {{0, "reach", 0, 0.5, "trajectory", "reach", 7.0, 30, 1000},
                         {1, "reach", 1, 0.25, "none", "", 6.0, 0, 0},
                         {2, "grasp", 2, 0.125, "trajectory", "approach", 5.0, 11, 0},
                         {3, "reach", 3, 1.5, "trajectory", "reach", 8.0, 30, 1000},
                         {4, "reach", 4, 0.75, "trajectory", "reach", 9.0, 30, 1000},
                         {5, "reach", 5, 0.0625, "done", "", 10.0, 0, 0}};
  const auto add = [&](PolicyState from, PolicyState to, TransitionCause cause) {
    report.transitions.push_back({from, to, cause, "prose that no count reads", 0, 0});
  };
  add(PolicyState::kReach, PolicyState::kReach, TransitionCause::kNoGraspFound);
  add(PolicyState::kReach, PolicyState::kReach, TransitionCause::kNoGraspFound);
  add(PolicyState::kGrasp, PolicyState::kReach, TransitionCause::kGraspMissed);  // retried
  add(PolicyState::kGrasp, PolicyState::kReach, TransitionCause::kGraspMissed);  // given up
  add(PolicyState::kGrasp, PolicyState::kReach, TransitionCause::kGraspMissed);
  add(PolicyState::kLift, PolicyState::kRelease, TransitionCause::kNoPlacementFound);
  add(PolicyState::kReach, PolicyState::kReach, TransitionCause::kNoProgress);
  add(PolicyState::kPlace, PolicyState::kRelease, TransitionCause::kNoProgress);
  add(PolicyState::kPlace, PolicyState::kReach, TransitionCause::kObjectDropped);
  add(PolicyState::kRelease, PolicyState::kReach, TransitionCause::kReleased);

  EpisodeResult r;
  AddPlannerReport(report, &r);
  EXPECT_EQ(r.outcome, "time limit");
  EXPECT_EQ(r.wall_s, 42.5);
  EXPECT_EQ(r.perception_s, 3.25);
  EXPECT_EQ(r.policy_calls, 6);
  EXPECT_EQ(r.planning_s, 3.1875);
  EXPECT_EQ(r.mppi_call_median_s, 0.75);
  EXPECT_EQ(r.no_grasp_found, 2);
  EXPECT_EQ(r.grasp_missed, 3);
  EXPECT_EQ(r.no_placement_found, 1);
  EXPECT_EQ(r.no_progress, 2);

  const std::vector<IssuedCommand> commands = IssuedCommands(report);
  ASSERT_EQ(commands.size(), 4u);  // not "none", not "done"; by robot time
  EXPECT_EQ(commands[0].purpose, "approach");
  EXPECT_EQ(commands[1].robot_time_s, 7.0);
  EXPECT_EQ(commands[3].robot_time_s, 9.0);
}

TEST(RearrangeResults, AThresholdSweepRunsEveryMethodAtEachThreshold) {
  const std::vector<RearrangeMethod> methods = {{"learned", "default"}, {"mc-fcl", "default"}};
  auto none = WithThresholds(methods, "");
  ASSERT_TRUE(none.ok());
  ASSERT_EQ(none->size(), 2u);
  EXPECT_EQ((*none)[0].Name(), "learned/default");  // the checker's own threshold
  auto swept = WithThresholds(methods, "0.4, 0.45");
  ASSERT_TRUE(swept.ok()) << swept.status();
  ASSERT_EQ(swept->size(), 4u);
  EXPECT_EQ((*swept)[0].Name(), "learned/default@0.4");
  EXPECT_EQ((*swept)[1].Name(), "learned/default@0.45");
  EXPECT_EQ((*swept)[2].Name(), "mc-fcl/default@0.4");
  EXPECT_EQ((*swept)[1].Group(), "learned/default");
  for (const char* bad : {"0", "1", "0.4,x", "-0.2", "0.5,0.5", "nan"}) {
    auto refused = WithThresholds(methods, bad);
    ASSERT_FALSE(refused.ok()) << bad;
    EXPECT_NE(refused.status().message().find("--thresholds"), absl::string_view::npos);
  }

  // Two thresholds of one method make a sweep: its rows, in threshold order.
  RearrangeRun run;
  run.scenes = 1;
  run.objects_per_scene = 4;
  for (double t : {0.5, 0.4}) {
    MethodSummary m;
    m.method = {"learned", "default", t};
    EpisodeResult e;
    e.objects = 4;
    e.grasps_attempted = 4;
    e.grasps_succeeded = t < 0.45 ? 2 : 4;
    e.placements_succeeded = t < 0.45 ? 2 : 3;
    e.collisions["ROBOT_OBJECT"] = t < 0.45 ? 1 : 5;
    e.collisions["ROBOT_TABLE"] = 1;
    e.robot_scene_deeper_than_1cm = t < 0.45 ? 0 : 2;
    m.episodes = {e};
    run.methods.push_back(m);
  }
  EXPECT_FALSE(HasThresholdSweep(RearrangeRun{1, 4, 0, "", {}, {run.methods[0]}}));
  ASSERT_TRUE(HasThresholdSweep(run));
  const std::string md = RearrangeMarkdown(run);
  const size_t low = md.find("| learned/default | 0.4 | 4 | 2 | 2 | 2 | 0 | 1.00 |");
  const size_t high = md.find("| learned/default | 0.5 | 4 | 4 | 3 | 6 | 2 | 2.00 |");
  ASSERT_NE(low, std::string::npos) << md;
  ASSERT_NE(high, std::string::npos) << md;
  EXPECT_LT(low, high);
  const std::string png = ::testing::TempDir() + "/threshold_sweep.png";
  ASSERT_TRUE(WriteThresholdSweepPng(png, run).ok());
  EXPECT_EQ(Slurp(png).substr(1, 3), "PNG");
  run.methods.pop_back();
  EXPECT_FALSE(WriteThresholdSweepPng(png, run).ok());

  const std::string json = ::testing::TempDir() + "/sweep.json";
  ASSERT_TRUE(WriteRearrangeJson(json, run).ok());
  EXPECT_DOUBLE_EQ(nlohmann::json::parse(Slurp(json))["methods"][0]["threshold"].get<double>(),
                   0.5);
}

TEST(RearrangeResults, AnEarlierRunReadsBackAsWritten) {
  RearrangeRun run;
  run.scenes = 1;
  run.objects_per_scene = 3;
  run.seed = 101;
  run.model = "models/compact-v1/model.scnmodel";
  run.planner_args = {"--rollouts=40"};
  for (double t : {0.4, 0.5}) {
    MethodSummary m;
    m.method = {"learned", "default", t};
    EpisodeResult e;
    e.objects = 3;
    e.outcome = "done";
    e.planner_exit = 0;
    e.grasps_attempted = 4;
    e.grasps_succeeded = 2;
    e.placements_succeeded = t < 0.45 ? 1 : 2;
    e.collisions["ROBOT_OBJECT"] = t < 0.45 ? 1 : 3;
    e.max_depth_m["ROBOT_OBJECT"] = 0.0125;
    e.robot_scene_deeper_than_1cm = 1;
    e.collision_list = {"ROBOT_OBJECT panda_hand object 2 depth 12.5 mm at 3.00 s during approach"};
    e.contacts_by_purpose = {{"approach", 1}};
    e.deep_contacts_by_purpose = {{"approach", 1}};
    e.wall_s = 12.5;
    e.grasp_missed = 2;
    m.episodes = {e};
    run.methods.push_back(m);
  }
  const std::string json = ::testing::TempDir() + "/earlier.json";
  ASSERT_TRUE(WriteRearrangeJson(json, run).ok());
  auto back = ReadRearrangeJson(json);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->seed, 101u);
  EXPECT_EQ(back->planner_args, run.planner_args);
  EXPECT_EQ(RearrangeMarkdown(*back), RearrangeMarkdown(run));
  const std::string again = ::testing::TempDir() + "/again.json";
  ASSERT_TRUE(WriteRearrangeJson(again, *back).ok());
  EXPECT_EQ(Slurp(again), Slurp(json));

  // Its sweep joins another run's trade-off panel.
  RearrangeRun other = run;
  other.model = "runs/x/best.scnmodel";
  const std::string png = ::testing::TempDir() + "/compared_sweep.png";
  ASSERT_TRUE(WriteThresholdSweepPng(png, other, {*back}).ok());
  EXPECT_EQ(Slurp(png).substr(1, 3), "PNG");
  EXPECT_EQ(ModelLabel(run.model), "compact-v1");
  EXPECT_EQ(ModelLabel(other.model), "best");
  EXPECT_EQ(ModelLabel(""), "");

  // Not a result: a clear error naming the file.
  EXPECT_TRUE(absl::IsNotFound(ReadRearrangeJson(::testing::TempDir() + "/none.json").status()));
  const std::string bad = ::testing::TempDir() + "/bad.json";
  std::ofstream(bad) << "{\"scenes\": 1}";
  auto refused = ReadRearrangeJson(bad);
  ASSERT_TRUE(absl::IsInvalidArgument(refused.status())) << refused.status();
  EXPECT_NE(refused.status().message().find(bad), absl::string_view::npos);
  std::ofstream(bad) << "not json";
  EXPECT_TRUE(absl::IsInvalidArgument(ReadRearrangeJson(bad).status()));
}

}  // namespace
}  // namespace scn::planner
