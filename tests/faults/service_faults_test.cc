// The collision service loses the planner's replica mid-episode: three
// scn_server replicas on the planner's own ring (--service-replicas with
// --route-key; the scale-out tests' other route, nginx hashing the key,
// fails over the same way), the one serving the key SIGKILLed after the
// first plan. The planner fails over once, uploads what the next replica
// lacks and its next call names again at most once, and the episode ends as the fault-free ring run does
// (tests/planner: done, one object moved): no contact in the simulator's
// ground truth.
#include <gtest/gtest.h>

#include "tests/faults/cell.h"

namespace scn::faults_testing {
namespace {

TEST(ServiceReplicaKilled, TheEpisodeFailsOverAndFinishesWithNothingHit) {
  const std::string dir = testing::MakeTempDir("scn_faults_replica");
  std::vector<std::unique_ptr<TestProcess>> replicas;
  std::string list;
  for (const char* name : {"replica-a", "replica-b", "replica-c"}) {
    replicas.push_back(StartServer(dir, name));
    ASSERT_TRUE(replicas.back()->listening()) << replicas.back()->log();
    list += (list.empty() ? "" : ",") + replicas.back()->target();
  }
  auto driver = StartDriver(dir, "0");
  ASSERT_TRUE(driver->listening()) << driver->log();
  const std::string out = dir + "/planner";
  std::vector<std::string> args = PlannerArgs("", driver->target(), out,
                                              {"--service-replicas", list, "--route-key",
                                               "planner-1", "--time-limit", "150"});
  args.erase(args.begin() + 1, args.begin() + 3);  // no --service
  TestProcess planner(dir, "planner", args);
  ASSERT_TRUE(planner.WaitForLog("-> trajectory", 120s)) << planner.log();
  // The key's replica is the one the planner named at start.
  TestProcess* serving = nullptr;
  const std::string log0 = planner.log();
  const size_t at = log0.find("planner: service ");
  for (auto& r : replicas)
    if (at != std::string::npos && log0.compare(at + 17, r->target().size(), r->target()) == 0)
      serving = r.get();
  ASSERT_NE(serving, nullptr) << log0;
  serving->Kill();

  EXPECT_EQ(planner.Wait(170s), 0) << planner.log();
  const std::string log = planner.log();
  EXPECT_NE(log.find(" 1 failovers"), std::string::npos) << log;
  // What the new replica lacked and the next call named (the scene, when
  // that call was a query on it) uploaded again, once at most; a call that
  // uploads anew needs none.
  const size_t summary = log.find(" re-uploads, ");
  ASSERT_NE(summary, std::string::npos) << log;
  const int reuploads = std::stoi(log.substr(log.rfind(", ", summary) + 2));
  std::cout << "replica killed: 1 failover, " << reuploads << " re-upload(s)\n";
  EXPECT_LE(reuploads, 1) << log;
  ExpectDoneWithNothingHit(out, driver->target(), log);
}

}  // namespace
}  // namespace scn::faults_testing
