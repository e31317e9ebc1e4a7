// The collision service loses the planner's replica mid-episode: three
// scn_server replicas, reached through the planner's own ring
// (--service-replicas with --route-key) or through the nginx balancer
// hashing the key (deploy/nginx), the one serving the key SIGKILLed after
// the first plan. The planner fails over once, uploads what the next replica
// lacks and its next call names again at most once, and the episode ends as the fault-free ring run does
// (tests/planner: done, one object moved): no contact in the simulator's
// ground truth.
#include <gtest/gtest.h>

#include <regex>

#include "tests/faults/cell.h"
#include "tests/scaleout/replicas.h"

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
  // Each cloud at most once: the scene, and the object a pose query names
  // with it when that is the first call on the new replica.
  EXPECT_LE(reuploads, 2) << log;
  ExpectDoneWithNothingHit(out, driver->target(), log);
}

// The same behind the balancer: the planner names one target (nginx, which
// hashes x-scn-route-key to a replica); the key's replica, read from the
// balancer's access log, is SIGKILLed after the first plan. nginx moves
// the key to the next replica on its ring (max_fails=1), which lacks what
// was uploaded before: the planner uploads each cloud a call names again
// at most once, the key's later calls reach another replica, and the
// episode ends as the fault-free run does, with nothing hit.
TEST(ServiceReplicaKilled, BehindTheBalancerTheEpisodeReuploadsOnceAndFinishes) {
  if (!scaleout_testing::Balancer::Available()) GTEST_SKIP() << "no nginx";
  const std::string dir = testing::MakeTempDir("scn_faults_balancer");
  std::vector<std::unique_ptr<TestProcess>> replicas;
  std::vector<std::string> targets;
  for (const char* name : {"replica-a", "replica-b", "replica-c"}) {
    replicas.push_back(StartServer(dir, name));
    ASSERT_TRUE(replicas.back()->listening()) << replicas.back()->log();
    targets.push_back(replicas.back()->target());
  }
  scaleout_testing::Balancer balancer(targets);
  ASSERT_TRUE(balancer.ok()) << balancer.log();
  auto driver = StartDriver(dir, "0");
  ASSERT_TRUE(driver->listening()) << driver->log();
  const std::string out = dir + "/planner";
  TestProcess planner(dir, "planner",
                      PlannerArgs(balancer.target(), driver->target(), out,
                                  {"--route-key", "planner-1", "--time-limit", "150"}));
  ASSERT_TRUE(planner.WaitForLog("-> trajectory", 120s)) << planner.log();
  // The replica nginx sent the key's calls to.
  std::smatch m;
  const std::string access = balancer.log();
  const std::regex first_upstream(R"(key=planner-1 upstream=([0-9.:]+))");
  ASSERT_TRUE(std::regex_search(access, m, first_upstream)) << access;
  TestProcess* serving = nullptr;
  for (auto& r : replicas)
    if (r->target() == m[1].str()) serving = r.get();
  ASSERT_NE(serving, nullptr) << access;
  serving->Kill();

  EXPECT_EQ(planner.Wait(170s), 0) << planner.log();
  const std::string log = planner.log();
  const size_t summary = log.find(" re-uploads, ");
  ASSERT_NE(summary, std::string::npos) << log;
  const int reuploads = std::stoi(log.substr(log.rfind(", ", summary) + 2));
  std::cout << "replica behind the balancer killed: " << reuploads << " re-upload(s)\n";
  EXPECT_LE(reuploads, 2) << log;  // each cloud at most once, as on the ring
  // The key's later calls went to another replica.
  const std::string after = balancer.log();
  const std::regex key_upstream(R"(key=planner-1 upstream=([0-9.:]+))");
  std::string last;
  for (std::sregex_iterator it(after.begin(), after.end(), key_upstream), end; it != end; ++it)
    last = (*it)[1].str();
  EXPECT_NE(last, serving->target()) << after;
  EXPECT_FALSE(last.empty()) << after;
  ExpectDoneWithNothingHit(out, driver->target(), log);
}

}  // namespace
}  // namespace scn::faults_testing
