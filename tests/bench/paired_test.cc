// Paired comparison of rearrangement runs: scene by scene, pooled over
// runs, with resampled intervals; and the tool's --paired mode.
#include "bench/rearrange/paired.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "core/common/child_process.h"

namespace scn::planner {
namespace {

// A run of one method over scenes 0..n-1 (seed `seed`) whose scene i placed
// placed[i] objects with contacts[i] robot-object contacts.
RearrangeRun MakeRun(const std::string& model, uint64_t seed, double threshold,
                     const std::vector<int>& placed, const std::vector<int>& contacts) {
  RearrangeRun run;
  run.model = model + "/model.scnmodel";
  run.seed = seed;
  run.scenes = static_cast<int>(placed.size());
  MethodSummary m;
  m.method = {"learned", "default", threshold};
  for (size_t i = 0; i < placed.size(); ++i) {
    EpisodeResult e;
    e.scene = static_cast<int>(i);
    e.placements_succeeded = placed[i];
    e.collisions["ROBOT_OBJECT"] = contacts[i];
    e.collisions["HELD_OBJECT"] = 100;  // not a robot-scene contact
    m.episodes.push_back(e);
  }
  run.methods.push_back(m);
  return run;
}

TEST(PairedTest, DifferencesArePairedByScenePooledAndBracketed) {
  // Two scene sets (seeds 21 and 101) on each side; the reference's first
  // set has one scene fewer, so 2 + 3 scenes pair.
  const std::vector<RearrangeRun> mine = {MakeRun("new", 21, 0.4, {5, 3, 4}, {1, 0, 2}),
                                          MakeRun("new", 101, 0.4, {6, 2, 2}, {0, 0, 1})};
  const std::vector<RearrangeRun> ref = {MakeRun("old", 21, 0.45, {4, 3}, {2, 2}),
                                         MakeRun("old", 101, 0.45, {5, 2, 1}, {1, 1, 1})};
  auto rows = PairEpisodes(mine, ref);
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 1u);
  const PairedDifference& r = (*rows)[0];
  EXPECT_EQ(r.method, "new learned/default@0.4");
  EXPECT_EQ(r.reference, "old learned/default@0.45");
  EXPECT_EQ(r.scenes, 5);
  EXPECT_EQ(r.placed, 5 + 3 + 6 + 2 + 2);
  EXPECT_EQ(r.reference_placed, 4 + 3 + 5 + 2 + 1);
  EXPECT_EQ(r.contacts, 1 + 0 + 0 + 0 + 1);
  EXPECT_EQ(r.reference_contacts, 2 + 2 + 1 + 1 + 1);
  // Per-scene placed differences 1, 0, 1, 0, 1: the resampled sum lies in
  // [0, 5] and its interval brackets the sum, 3, and is not a point.
  EXPECT_GE(r.placed_low, 0);
  EXPECT_LE(r.placed_high, 5);
  EXPECT_LE(r.placed_low, 3);
  EXPECT_GE(r.placed_high, 3);
  EXPECT_LT(r.placed_low, r.placed_high);
  EXPECT_LE(r.contacts_low, -5);
  EXPECT_GE(r.contacts_high, -5);
  // The same inputs give the same report.
  auto again = PairEpisodes(mine, ref);
  ASSERT_TRUE(again.ok());
  EXPECT_EQ(PairedMarkdown(*again), PairedMarkdown(*rows));
  EXPECT_NE(PairedMarkdown(*rows).find("| 5 | 18 vs 15 | +3 ("), std::string::npos)
      << PairedMarkdown(*rows);
}

TEST(PairedTest, ARunAgainstItselfDiffersByNothing) {
  const std::vector<RearrangeRun> a = {MakeRun("m", 1, 0.5, {3, 1, 4, 1}, {5, 9, 2, 6})};
  auto rows = PairEpisodes(a, a);
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 1u);
  EXPECT_EQ((*rows)[0].placed_low, 0);
  EXPECT_EQ((*rows)[0].placed_high, 0);
  EXPECT_EQ((*rows)[0].contacts_low, 0);
  EXPECT_EQ((*rows)[0].contacts_high, 0);
}

TEST(PairedTest, AmbiguousOrDisjointRunsAreRefused) {
  const RearrangeRun a = MakeRun("m", 1, 0.5, {1, 2}, {0, 0});
  // The same scene seed twice on one side (seed 1 scene 1 and seed 2 scene 0).
  const RearrangeRun overlap = MakeRun("m", 2, 0.5, {1}, {0});
  EXPECT_TRUE(absl::IsInvalidArgument(PairEpisodes({a, overlap}, {a}).status()));
  // No scene in common.
  EXPECT_TRUE(
      absl::IsInvalidArgument(PairEpisodes({a}, {MakeRun("m", 50, 0.5, {1}, {0})}).status()));
  // Different checkers are not paired.
  RearrangeRun other = a;
  other.methods[0].method.checker = "mc-fcl";
  EXPECT_TRUE(absl::IsInvalidArgument(PairEpisodes({a}, {other}).status()));
  PairedOptions few;
  few.resamples = 10;
  EXPECT_TRUE(absl::IsInvalidArgument(PairEpisodes({a}, {a}, few).status()));
}

// One run of two checkers, passed as both sides: across_methods pairs each
// checker with the other on the same scenes, and never with itself.
TEST(PairedTest, AcrossMethodsPairsOneCheckerWithAnother) {
  RearrangeRun run = MakeRun("m", 8001, 0.0, {5, 3, 6}, {2, 1, 0});
  MethodSummary fcl = run.methods[0];
  fcl.method.checker = "mc-fcl";
  for (size_t i = 0; i < fcl.episodes.size(); ++i) fcl.episodes[i].placements_succeeded = 4;
  run.methods.push_back(fcl);
  PairedOptions across;
  across.across_methods = true;
  auto rows = PairEpisodes({run}, {run}, across);
  ASSERT_TRUE(rows.ok()) << rows.status();
  ASSERT_EQ(rows->size(), 2u);
  EXPECT_EQ((*rows)[0].method, "m learned/default");
  EXPECT_EQ((*rows)[0].reference, "m mc-fcl/default");
  EXPECT_EQ((*rows)[0].placed, 14);
  EXPECT_EQ((*rows)[0].reference_placed, 12);
  EXPECT_EQ((*rows)[1].method, "m mc-fcl/default");
  // Without it, each checker pairs only with itself.
  auto own = PairEpisodes({run}, {run});
  ASSERT_TRUE(own.ok());
  ASSERT_EQ(own->size(), 2u);
  EXPECT_EQ((*own)[0].method, (*own)[0].reference);
}

TEST(PairedTest, TheToolPrintsThePairedTable) {
  const std::string dir = ::testing::TempDir();
  ASSERT_TRUE(
      WriteRearrangeJson(dir + "/paired_a.json", MakeRun("new", 7, 0.4, {2, 3}, {1, 1})).ok());
  ASSERT_TRUE(
      WriteRearrangeJson(dir + "/paired_b.json", MakeRun("old", 7, 0.45, {1, 3}, {2, 0})).ok());
  auto tool = ChildProcess::Start({SCN_BENCH_REARRANGE_BIN, "--paired", dir + "/paired_a.json",
                                   "--against", dir + "/paired_b.json"},
                                  dir + "/paired_tool.log");
  ASSERT_TRUE(tool.ok()) << tool.status();
  auto code = (*tool)->Wait(std::chrono::seconds(60));
  ASSERT_TRUE(code.ok());
  EXPECT_EQ(*code, 0) << (*tool)->LogTail();
  std::ifstream in(dir + "/paired_tool.log");
  std::stringstream ss;
  ss << in.rdbuf();
  EXPECT_NE(ss.str().find("| new learned/default@0.4 | old learned/default@0.45 | 2 | 5 vs 4 | +1"),
            std::string::npos)
      << ss.str();
  auto alone = ChildProcess::Start({SCN_BENCH_REARRANGE_BIN, "--paired", dir + "/paired_a.json"},
                                   dir + "/paired_alone.log");
  ASSERT_TRUE(alone.ok());
  auto alone_code = (*alone)->Wait(std::chrono::seconds(60));
  ASSERT_TRUE(alone_code.ok());
  EXPECT_EQ(*alone_code, 2);
}

}  // namespace
}  // namespace scn::planner
