// Loopback scale-out: three real scn_server replicas, reached through nginx
// (deploy/nginx) or through the client's own consistent-hash ring; many
// route keys. Checks that each key's uploads and queries land on one
// replica, that keys spread over the replicas, and that when the replica
// owning a key is stopped with SIGTERM the key moves, the client re-uploads
// on its own and every query still gets its right answer.
#include <gtest/gtest.h>

#include <atomic>
#include <csignal>
#include <cstdio>
#include <map>
#include <set>
#include <string>
#include <thread>
#include <vector>

#include "client/collision_client.h"
#include "client/hash_ring.h"
#include "client/replicated_client.h"
#include "core/geometry/pose.h"
#include "core/geometry/pose_rows.h"
#include "tests/scaleout/replicas.h"

namespace scn::client {
namespace {

using namespace scaleout_testing;

constexpr int kKeys = 24;  // P(some replica gets no key) ~ 3 (2/3)^24 < 1e-3
constexpr int kPoses = 64;

// The route keys: "planner-K", or "planner-S-K" once SpreadKeysOver has
// picked a salt S.
int g_key_salt = 0;
std::string Key(int k) {
  return "planner-" + (g_key_salt > 0 ? std::to_string(g_key_salt) + "-" : "") + std::to_string(k);
}

// The client ring is a pure function of the replicas' addresses, which are
// free ports: for about one port triple in 3,000 the kKeys keys all land
// on two replicas (measured over random triples). Ring-mode tests need every
// replica to serve a key, so the keys get a salt until they spread, as an
// operator would choose keys for a test of failover; the spread itself is
// the ring's, tested in hash_ring_test.
void SpreadKeysOver(const std::vector<std::string>& targets) {
  for (g_key_salt = 0;; ++g_key_salt) {
    const HashRing ring(targets);
    std::set<int> used;
    for (int k = 0; k < kKeys; ++k) used.insert(ring.Lookup(Key(k)));
    if (used.size() == targets.size()) return;
  }
}

// A table plane z = 0 sampled every 5 mm over [-0.3, 0.3]^2 m, plus one
// marker point far from the queried region that makes each key's scene
// (and so its content-hash id) distinct.
std::vector<float> PlaneScene(int k) {
  std::vector<float> cloud;
  for (int i = -60; i <= 60; ++i)
    for (int j = -60; j <= 60; ++j) cloud.insert(cloud.end(), {0.005f * i, 0.005f * j, 0.f});
  cloud.insert(cloud.end(), {0.45f, 0.75f, 0.25f - 0.002f * k});
  return cloud;
}

// A 2 cm cube of 5 x 5 x 5 points centred on the object origin.
std::vector<float> CubeObject() {
  std::vector<float> cloud;
  for (int i = -2; i <= 2; ++i)
    for (int j = -2; j <= 2; ++j)
      for (int l = -2; l <= 2; ++l) cloud.insert(cloud.end(), {0.005f * i, 0.005f * j, 0.005f * l});
  return cloud;
}

// Poses over the plane: pose i of key k sits 4 mm above it (colliding with
// the 1 cm clearance: the cube reaches below the plane) when Colliding(k, i),
// else 10 cm above (free).
bool Colliding(int k, int i) { return (7 * i + k) % 3 == 0; }

std::vector<float> Poses(int k) {
  std::vector<float> poses(12 * kPoses);
  for (int i = 0; i < kPoses; ++i) {
    const Vec3 t(-0.2 + 0.4 * ((i * 37 + k) % 64) / 63.0, -0.2 + 0.4 * ((i * 11) % 64) / 63.0,
                 Colliding(k, i) ? 0.004 : 0.1);
    PoseToRow12(MakePose(Mat3::Identity(), t), poses.data() + 12 * i);
  }
  return poses;
}

// Wrong answers in `r` for key k (every pose counts when the call failed).
int WrongAnswers(const absl::StatusOr<QueryResult>& r, int k) {
  if (!r.ok() || static_cast<int>(r->collision.size()) != kPoses) return kPoses;
  int wrong = 0;
  for (int i = 0; i < kPoses; ++i) wrong += (r->collision[i] != 0) != Colliding(k, i);
  return wrong;
}

// Odd keys hold no clouds in the client: the caller's callback uploads them
// again (regenerating them), the other way a moved key is restored.
void ReuploadOddKeysByCallback(int k, ReplicatedClientOptions* o) {
  if (k % 2 == 0) return;
  o->keep_clouds = false;
  o->reupload = [k](const std::string& id, ReplicatedClient& client) -> absl::Status {
    if (id.rfind("scene-", 0) == 0) {
      const std::vector<float> scene = PlaneScene(k);
      return client.UploadScene(scene.data(), scene.size() / 3).status();
    }
    const std::vector<float> object = CubeObject();
    return client.UploadObject(object.data(), object.size() / 3).status();
  };
}

// Key k through the client's own ring over `targets`: quick retries, and a
// replica that failed stays out for the whole test.
ReplicatedClientOptions RingOptions(const std::vector<std::string>& targets, int k) {
    ReplicatedClientOptions o;
    o.replicas = targets;
    o.client.route_key = Key(k);
    o.client.deadline = std::chrono::milliseconds(10000);
    o.client.max_attempts = 2;
    o.client.initial_backoff = std::chrono::milliseconds(20);
    o.replica_down_for = std::chrono::milliseconds(30000);
    ReuploadOddKeysByCallback(k, &o);
    return o;
}

struct KeyState {
  std::unique_ptr<ReplicatedClient> client;
  std::string scene_id, object_id;
  std::string replica;  // replica_name serving the key
};

class ScaleOut : public ::testing::Test {
 protected:
  void StartReplicas() {
    for (int i = 0; i < 3; ++i) {
      replicas_.push_back(std::make_unique<Replica>(
          "replica-" + std::to_string(i),
          std::vector<std::string>{"--drain-grace-ms", "300", "--shutdown-timeout-ms", "3000"}));
      ASSERT_TRUE(replicas_.back()->ok()) << replicas_.back()->log();
      ClientOptions o;
      o.target = replicas_.back()->target();
      o.deadline = std::chrono::milliseconds(10000);
      auto c = CollisionClient::Connect(o);
      ASSERT_TRUE(c.ok()) << c.status();
      direct_.push_back(std::move(*c));
    }
  }
  std::vector<std::string> Targets() const {
    std::vector<std::string> t;
    for (const auto& r : replicas_) t.push_back(r->target());
    return t;
  }

  // Cache lookups (hits + misses) per live replica, read directly: each
  // upload costs one, each pose query two (scene and object).
  std::map<std::string, int64_t> Lookups() {
    std::map<std::string, int64_t> out;
    for (size_t i = 0; i < replicas_.size(); ++i) {
      if (!replicas_[i]->process().Running()) continue;
      auto info = direct_[i]->GetServerInfo();
      EXPECT_TRUE(info.ok()) << info.status();
      if (info.ok()) out[info->replica_name] = info->cache_hits + info->cache_misses;
    }
    return out;
  }

  // Per key: which replica serves it; upload and three queries; checks that
  // exactly that replica saw them, and that every key's answers are right.
  void UploadAndQueryEveryKey(const std::function<ReplicatedClientOptions(int)>& options) {
    const std::vector<float> object = CubeObject();
    for (int k = 0; k < kKeys; ++k) {
      KeyState s;
      auto c = ReplicatedClient::Create(options(k));
      ASSERT_TRUE(c.ok()) << c.status();
      s.client = std::move(*c);
      auto info = s.client->GetServerInfo();
      ASSERT_TRUE(info.ok()) << info.status();
      s.replica = info->replica_name;
      const auto before = Lookups();
      const std::vector<float> scene = PlaneScene(k);
      auto up = s.client->UploadScene(scene.data(), scene.size() / 3);
      ASSERT_TRUE(up.ok()) << up.status();
      s.scene_id = up->id;
      auto obj = s.client->UploadObject(object.data(), object.size() / 3);
      ASSERT_TRUE(obj.ok()) << obj.status();
      s.object_id = obj->id;
      const std::vector<float> poses = Poses(k);
      for (int q = 0; q < 3; ++q)
        EXPECT_EQ(
            WrongAnswers(s.client->QueryPoses(s.scene_id, s.object_id, poses.data(), kPoses), k), 0)
            << Key(k);
      const auto after = Lookups();
      for (const auto& [name, n] : after)
        EXPECT_EQ(n - before.at(name), name == s.replica ? 2 + 3 * 2 : 0)
            << Key(k) << " served by " << s.replica << ", replica " << name;
      auto again = s.client->GetServerInfo();
      ASSERT_TRUE(again.ok());
      EXPECT_EQ(again->replica_name, s.replica) << Key(k);
      keys_.push_back(std::move(s));
    }
    std::map<std::string, int> per_replica;
    for (const auto& s : keys_) ++per_replica[s.replica];
    EXPECT_EQ(per_replica.size(), 3u) << "route keys did not spread over the three replicas";
  }

  // SIGTERM to the replica serving key 0 while every key keeps querying
  // from its own thread;
  // then checks that only its keys moved, each re-uploaded on its own, and
  // that no query failed or answered wrongly.
  void StopOneReplicaAndQueryThrough() {
    const std::string victim = keys_[0].replica;
    Replica* stopped = nullptr;
    for (auto& r : replicas_)
      if (r->name() == victim) stopped = r.get();
    ASSERT_NE(stopped, nullptr);
    // One thread per key keeps querying from before the signal until two
    // rounds after the replica has exited.
    std::atomic<int> wrong{0}, calls{0}, calls_while_stopping{0};
    std::atomic<bool> exited{false};
    std::vector<std::thread> threads;
    for (int k = 0; k < kKeys; ++k)
      threads.emplace_back([&, k] {
        const std::vector<float> poses = Poses(k);
        const auto deadline = Clock::now() + 30s;
        int after_exit = 0;
        while (after_exit < 2 && Clock::now() < deadline) {
          if (exited) ++after_exit;
          auto r = keys_[k].client->QueryPoses(keys_[k].scene_id, keys_[k].object_id, poses.data(),
                                               kPoses);
          EXPECT_TRUE(r.ok()) << Key(k) << ": " << r.status();
          wrong += WrongAnswers(r, k);
          ++calls;
          if (!exited) ++calls_while_stopping;
        }
      });
    std::this_thread::sleep_for(50ms);
    stopped->process().Signal(SIGTERM);
    EXPECT_EQ(stopped->process().Wait(20s).value_or(-1), 0) << stopped->log();
    exited = true;
    for (auto& t : threads) t.join();
    EXPECT_EQ(wrong.load(), 0) << "over " << calls.load() << " queries";
    EXPECT_GE(calls_while_stopping.load(), kKeys);

    int moved = 0;
    for (int k = 0; k < kKeys; ++k) {
      auto info = keys_[k].client->GetServerInfo();
      ASSERT_TRUE(info.ok()) << info.status();
      const auto stats = keys_[k].client->stats();
      if (keys_[k].replica == victim) {
        ++moved;
        EXPECT_NE(info->replica_name, victim) << Key(k);
        EXPECT_EQ(stats.reuploads, 2) << Key(k) << ": scene and object uploaded again, once";
      } else {
        EXPECT_EQ(info->replica_name, keys_[k].replica) << Key(k) << " moved needlessly";
        EXPECT_EQ(stats.reuploads, 0) << Key(k);
      }
    }
    EXPECT_GE(moved, 1);
    int moved_by_callback = 0;
    for (int k = 1; k < kKeys; k += 2) moved_by_callback += keys_[k].replica == victim;
    std::printf("%d of %d keys moved off %s, %d of them restored by the caller's callback\n", moved,
                kKeys, victim.c_str(), moved_by_callback);
  }

  std::vector<std::unique_ptr<Replica>> replicas_;
  std::vector<std::unique_ptr<CollisionClient>> direct_;
  std::vector<KeyState> keys_;
};

TEST_F(ScaleOut, NginxRoutesByKeyAndClientsSurviveAReplicaStopping) {
  if (!Balancer::Available())
    GTEST_SKIP() << SCN_NGINX_BIN << " not found: install nginx-light (scripts/install_deps.sh)";
  StartReplicas();
  Balancer nginx(Targets());
  ASSERT_TRUE(nginx.ok()) << nginx.log();
  UploadAndQueryEveryKey([&](int k) {
    ReplicatedClientOptions o;
    o.client.target = nginx.target();
    o.client.route_key = Key(k);
    o.client.deadline = std::chrono::milliseconds(10000);
    ReuploadOddKeysByCallback(k, &o);
    return o;
  });
  StopOneReplicaAndQueryThrough();
  if (HasFailure()) ADD_FAILURE() << "nginx log:\n" << nginx.log();
}

TEST_F(ScaleOut, ClientRingRoutesByKeyAndFailsOverWithoutABalancer) {
  StartReplicas();
  const std::vector<std::string> targets = Targets();
  SpreadKeysOver(targets);
  UploadAndQueryEveryKey([&](int k) { return RingOptions(targets, k); });
  // The ring's choice is the replica that answered.
  std::map<std::string, std::string> name_of;
  for (const auto& r : replicas_) name_of[r->target()] = r->name();
  for (const auto& s : keys_) EXPECT_EQ(name_of[s.client->CurrentTarget()], s.replica);
  StopOneReplicaAndQueryThrough();
  for (const auto& s : keys_)
    if (s.replica == keys_[0].replica) {
      EXPECT_GE(s.client->stats().failovers, 1);
    }
}

// Streamed batches (ReplicatedClient::QueryBatch) through the client ring
// while the replica serving key 0 is killed (SIGKILL: its open streams break
// mid-batch, nothing is drained): every request of every batch is answered
// right, the moved keys re-upload on their own, and the requests of the
// broken streams are sent again on the next replica.
TEST_F(ScaleOut, StreamedBatchesFailOverWithNothingLost) {
  StartReplicas();
  const std::vector<std::string> targets = Targets();
  SpreadKeysOver(targets);
  UploadAndQueryEveryKey([&](int k) { return RingOptions(targets, k); });
  const std::string victim = keys_[0].replica;
  Replica* killed = nullptr;
  for (auto& r : replicas_)
    if (r->name() == victim) killed = r.get();
  ASSERT_NE(killed, nullptr);

  constexpr int kBatch = 150;  // requests a stream: long enough to be cut
  std::atomic<int> wrong{0}, failed{0}, batches{0};
  std::atomic<bool> exited{false};
  std::vector<std::thread> threads;
  for (int k = 0; k < kKeys; ++k) {
    if (keys_[k].replica != victim && k % 6 != 1) continue;  // the victim's keys and a few others
    threads.emplace_back([&, k] {
      std::vector<StreamRequest> batch(kBatch);
      for (int i = 0; i < kBatch; ++i) {
        batch[i].request_id = 1000 + i;
        batch[i].scene_id = keys_[k].scene_id;
        batch[i].object_id = keys_[k].object_id;
        batch[i].poses_W = Poses(k);
      }
      const auto deadline = Clock::now() + 30s;
      int after_exit = 0;
      while (after_exit < 2 && Clock::now() < deadline) {
        if (exited) ++after_exit;
        auto r = keys_[k].client->QueryBatch(batch);
        ++batches;
        if (!r.ok()) {
          ADD_FAILURE() << Key(k) << ": " << r.status();
          ++failed;
          continue;
        }
        EXPECT_EQ(r->size(), static_cast<size_t>(kBatch));
        for (size_t i = 0; i < r->size(); ++i) {
          EXPECT_EQ((*r)[i].request_id, batch[i].request_id) << Key(k);
          if (!(*r)[i].status.ok()) {
            ADD_FAILURE() << Key(k) << " request " << i << ": " << (*r)[i].status;
            ++failed;
            continue;
          }
          wrong += WrongAnswers((*r)[i], k);
        }
      }
    });
  }
  std::this_thread::sleep_for(100ms);
  killed->process().Kill();
  exited = true;
  for (auto& t : threads) t.join();
  EXPECT_EQ(wrong.load(), 0);
  EXPECT_EQ(failed.load(), 0);
  int64_t resent = 0;
  for (int k = 0; k < kKeys; ++k) {
    const auto stats = keys_[k].client->stats();
    if (keys_[k].replica == victim) {
      EXPECT_GE(stats.failovers, 1) << Key(k);
      EXPECT_EQ(stats.reuploads, 2) << Key(k) << ": scene and object uploaded again, once";
      resent += stats.resent;
    } else {
      EXPECT_EQ(stats.failovers, 0) << Key(k) << " moved needlessly";
      EXPECT_EQ(stats.reuploads, 0) << Key(k);
    }
  }
  // Every victim key was streaming when the replica died.
  EXPECT_GE(resent, 1);
  std::printf("%d batches of %d requests; %lld requests of broken streams sent again\n",
              batches.load(), kBatch, static_cast<long long>(resent));
}

TEST(ReplicaList, ResolvesANameToEveryAddress) {
  auto r = ResolveReplicas("localhost:50051");
  ASSERT_TRUE(r.ok()) << r.status();
  bool v4 = false;
  for (const auto& a : *r) v4 |= a == "127.0.0.1:50051";
  EXPECT_TRUE(v4);
  EXPECT_EQ(ResolveReplicas("localhost").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_FALSE(ResolveReplicas("no-such-host.invalid:1").ok());
}

}  // namespace
}  // namespace scn::client
