#include "client/replicated_client.h"

#include <arpa/inet.h>
#include <netdb.h>
#include <sys/socket.h>

#include <algorithm>
#include <atomic>
#include <map>
#include <mutex>
#include <set>
#include <thread>

#include "absl/strings/str_cat.h"
#include "client/hash_ring.h"
#include "spdlog/spdlog.h"

namespace scn::client {
namespace {

using Clock = std::chrono::steady_clock;

// What is needed to upload an id again.
struct HeldCloud {
  bool scene = true;
  std::vector<float> cloud;  // n x 3
  std::optional<Pose> X_WM;
  std::string checker;
};

struct Backend {
  std::string target;
  std::unique_ptr<CollisionClient> client;
  Clock::time_point down_until{};
};

}  // namespace

absl::StatusOr<std::vector<std::string>> ResolveReplicas(const std::string& host_port) {
  const size_t colon = host_port.rfind(':');
  if (colon == std::string::npos || colon + 1 == host_port.size())
    return absl::InvalidArgumentError(absl::StrCat("'", host_port, "' has no :port"));
  std::string host = host_port.substr(0, colon);
  const std::string port = host_port.substr(colon + 1);
  if (host.size() >= 2 && host.front() == '[' && host.back() == ']')
    host = host.substr(1, host.size() - 2);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), port.c_str(), &hints, &res);
  if (rc != 0)
    return absl::NotFoundError(absl::StrCat("cannot resolve ", host, ": ", ::gai_strerror(rc)));
  std::set<std::string> out;
  for (addrinfo* a = res; a != nullptr; a = a->ai_next) {
    char buf[INET6_ADDRSTRLEN] = {};
    if (a->ai_family == AF_INET) {
      ::inet_ntop(AF_INET, &reinterpret_cast<sockaddr_in*>(a->ai_addr)->sin_addr, buf, sizeof(buf));
      out.insert(absl::StrCat(buf, ":", port));
    } else if (a->ai_family == AF_INET6) {
      ::inet_ntop(AF_INET6, &reinterpret_cast<sockaddr_in6*>(a->ai_addr)->sin6_addr, buf,
                  sizeof(buf));
      out.insert(absl::StrCat("[", buf, "]:", port));
    }
  }
  ::freeaddrinfo(res);
  if (out.empty()) return absl::NotFoundError(absl::StrCat(host, " has no address"));
  return std::vector<std::string>(out.begin(), out.end());
}

struct ReplicatedClient::Impl {
  ReplicatedClientOptions options;
  std::vector<Backend> backends;
  std::unique_ptr<HashRing> ring;  // null: one balancer target
  mutable std::mutex mu;           // guards backends[].down_until and held
  std::map<std::string, std::shared_ptr<const HeldCloud>> held;
  std::atomic<int64_t> reuploads{0}, failovers{0}, resent{0};

  const std::string& key() const { return options.client.route_key; }

  int Pick() const {
    if (!ring) return 0;
    std::lock_guard<std::mutex> lock(mu);
    const auto now = Clock::now();
    const int i = ring->Lookup(key(), [&](int b) { return backends[b].down_until > now; });
    // Every replica marked down: try the key's own one rather than fail.
    return i >= 0 ? i : ring->Lookup(key());
  }

  // op(client) on the key's replica; in ring mode an UNAVAILABLE replica is
  // left out for replica_down_for and the call moves to the next one.
  // A replica going away answers UNAVAILABLE, or CANCELLED for a call it
  // had accepted when its server shut down (this client never cancels a
  // unary call itself); both are safe to send again, every call being
  // idempotent.
  static bool ReplicaGone(const absl::Status& st) {
    return st.code() == absl::StatusCode::kUnavailable || st.code() == absl::StatusCode::kCancelled;
  }

  // Calls (or streams) sent to the key before a replica going away reaches
  // the caller: every replica once on the ring; through a balancer, which
  // picks the replica itself, three.
  int Tries() const { return ring ? static_cast<int>(backends.size()) : 3; }

  // Backend b went away (`why`): on the ring it is left out for
  // replica_down_for and the key moves to the next replica; through a
  // balancer the work is sent again after the client's backoff.
  void ReplicaWentAway(int b, const absl::Status& why) {
    if (!ring) {
      spdlog::warn("route key '{}': {} through {}; sending again", key(),
                   std::string(why.message()), backends[b].target);
      std::this_thread::sleep_for(options.client.initial_backoff);
      return;
    }
    {
      std::lock_guard<std::mutex> lock(mu);
      backends[b].down_until = Clock::now() + options.replica_down_for;
    }
    ++failovers;
    spdlog::warn("route key '{}': replica {} unavailable ({}); moving to the next on the ring",
                 key(), backends[b].target, std::string(why.message()));
  }

  template <typename T, typename Op>
  absl::StatusOr<T> OnReplica(Op&& op) {
    absl::StatusOr<T> r = absl::UnavailableError("no replica");
    for (int t = 0; t < Tries(); ++t) {
      const int b = Pick();
      r = op(*backends[b].client);
      if (!ReplicaGone(r.status())) return r;
      ReplicaWentAway(b, r.status());
    }
    return r;
  }

  // Uploads `ids` again through `c`, each from its held cloud or the
  // caller's callback; the status of the first that fails.
  absl::Status Restore(const std::vector<std::string>& ids, CollisionClient& c,
                       ReplicatedClient& self) {
    for (const auto& id : ids) {
      if (id.empty()) continue;
      std::shared_ptr<const HeldCloud> h;
      {
        std::lock_guard<std::mutex> lock(mu);
        auto it = held.find(id);
        if (it != held.end()) h = it->second;
      }
      absl::Status st;
      if (h) {
        const int64_t n = static_cast<int64_t>(h->cloud.size() / 3);
        auto up = h->scene
                      ? c.UploadScene(h->cloud.data(), n, h->X_WM ? &*h->X_WM : nullptr, h->checker)
                      : c.UploadObject(h->cloud.data(), n, h->checker);
        st = up.status();
        if (up.ok() && up->id != id)
          st = absl::InternalError(absl::StrCat("re-upload of ", id, " returned id ", up->id));
      } else if (options.reupload) {
        st = options.reupload(id, self);
      } else {
        return absl::NotFoundError(absl::StrCat(id, " is not cached and not held for re-upload"));
      }
      if (!st.ok()) return st;
      ++reuploads;
    }
    return absl::OkStatus();
  }

  // query(client) with re-uploads of `ids` on NOT_FOUND, on the replica the
  // key goes to (re-upload and retry stay on that replica).
  template <typename Query, typename Result = QueryResult>
  absl::StatusOr<Result> WithReuploads(const std::vector<std::string>& ids, Query&& query,
                                       ReplicatedClient& self) {
    return OnReplica<Result>([&](CollisionClient& c) -> absl::StatusOr<Result> {
      absl::StatusOr<Result> r = query(c);
      for (int k = 0; k < options.max_reuploads && r.status().code() == absl::StatusCode::kNotFound;
           ++k) {
        spdlog::warn("route key '{}': {} on {}; uploading again and retrying", key(),
                     std::string(r.status().message()), c.options().target);
        const absl::Status st = Restore(ids, c, self);
        if (!st.ok()) return st.code() == absl::StatusCode::kNotFound ? r.status() : st;
        r = query(c);
      }
      return r;
    });
  }

  void Hold(const std::string& id, bool scene, const float* cloud, int64_t n, const Pose* X_WM,
            const std::string& checker) {
    if (!options.keep_clouds) return;
    auto h = std::make_shared<HeldCloud>();
    h->scene = scene;
    h->cloud.assign(cloud, cloud + 3 * n);
    if (X_WM != nullptr) h->X_WM = *X_WM;
    h->checker = checker;
    std::lock_guard<std::mutex> lock(mu);
    held[id] = std::move(h);
  }
};

namespace {

// The targets Create connects to, in order: every replica, or client.target.
absl::StatusOr<std::vector<std::string>> Targets(const ReplicatedClientOptions& options) {
  std::vector<std::string> targets = options.replicas;
  if (targets.empty()) targets.push_back(options.client.target);
  std::set<std::string> seen;
  for (const auto& t : targets) {
    if (!seen.insert(t).second)
      return absl::InvalidArgumentError(absl::StrCat("replica ", t, " is listed twice"));
  }
  return targets;
}

}  // namespace

absl::StatusOr<std::unique_ptr<ReplicatedClient>> ReplicatedClient::Create(
    const ReplicatedClientOptions& options) {
  absl::StatusOr<std::vector<std::string>> targets = Targets(options);
  if (!targets.ok()) return targets.status();
  std::vector<std::shared_ptr<grpc::Channel>> channels;
  for (const auto& t : *targets) {
    ClientOptions o = options.client;
    o.target = t;
    auto channel = MakeChannel(o);
    if (!channel.ok()) return channel.status();
    channels.push_back(std::move(*channel));
  }
  return Create(options, channels);
}

absl::StatusOr<std::unique_ptr<ReplicatedClient>> ReplicatedClient::Create(
    const ReplicatedClientOptions& options,
    const std::vector<std::shared_ptr<grpc::Channel>>& channels) {
  absl::StatusOr<std::vector<std::string>> targets = Targets(options);
  if (!targets.ok()) return targets.status();
  if (channels.size() != targets->size()) {
    return absl::InvalidArgumentError(absl::StrCat("ReplicatedClient: ", channels.size(),
                                                   " channels for ", targets->size(), " targets"));
  }
  auto impl = std::make_unique<Impl>();
  impl->options = options;
  for (size_t i = 0; i < channels.size(); ++i) {
    if (channels[i] == nullptr)
      return absl::InvalidArgumentError(
          absl::StrCat("ReplicatedClient: no channel for ", (*targets)[i]));
    ClientOptions o = options.client;
    o.target = (*targets)[i];
    impl->backends.push_back(
        Backend{(*targets)[i], std::make_unique<CollisionClient>(channels[i], o), {}});
  }
  if (!options.replicas.empty())
    impl->ring = std::make_unique<HashRing>(options.replicas, options.ring_points_per_replica);
  return std::unique_ptr<ReplicatedClient>(new ReplicatedClient(std::move(impl)));
}

ReplicatedClient::ReplicatedClient(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
ReplicatedClient::~ReplicatedClient() = default;

absl::StatusOr<UploadResult> ReplicatedClient::DoUploadScene(const float* cloud_W, int64_t n,
                                                             const Pose* X_WM,
                                                             const std::string& checker) {
  auto r = impl_->OnReplica<UploadResult>(
      [&](CollisionClient& c) { return c.UploadScene(cloud_W, n, X_WM, checker); });
  if (r.ok()) impl_->Hold(r->id, true, cloud_W, n, X_WM, checker);
  return r;
}

absl::StatusOr<UploadResult> ReplicatedClient::DoUploadObject(const float* cloud_O, int64_t n,
                                                              const std::string& checker) {
  auto r = impl_->OnReplica<UploadResult>(
      [&](CollisionClient& c) { return c.UploadObject(cloud_O, n, checker); });
  if (r.ok()) impl_->Hold(r->id, false, cloud_O, n, nullptr, checker);
  return r;
}

absl::StatusOr<QueryResult> ReplicatedClient::DoQueryPoses(const std::string& scene_id,
                                                           const std::string& object_id,
                                                           const float* poses_W, int64_t n,
                                                           std::optional<float> threshold) {
  return impl_->WithReuploads(
      {scene_id, object_id},
      [&](CollisionClient& c) { return c.QueryPoses(scene_id, object_id, poses_W, n, threshold); },
      *this);
}

absl::StatusOr<QueryResult> ReplicatedClient::DoQueryRobot(const std::string& scene_id,
                                                           const RobotQuery& query,
                                                           std::optional<float> threshold) {
  return impl_->WithReuploads(
      {scene_id, query.attached_object_id},
      [&](CollisionClient& c) { return c.QueryRobot(scene_id, query, threshold); }, *this);
}

absl::StatusOr<TrajectoryQueryResult> ReplicatedClient::DoQueryTrajectories(
    const std::string& scene_id, const TrajectoryRequest& query, std::optional<float> threshold) {
  auto send = [&](CollisionClient& c) { return c.QueryTrajectories(scene_id, query, threshold); };
  return impl_->WithReuploads<decltype(send)&, TrajectoryQueryResult>(
      {scene_id, query.attached_object_id}, send, *this);
}

absl::StatusOr<std::vector<QueryResult>> ReplicatedClient::QueryBatch(
    const std::vector<StreamRequest>& requests, std::optional<std::chrono::milliseconds> deadline) {
  Impl& m = *impl_;
  const size_t n = requests.size();
  std::map<uint64_t, size_t> index;
  for (size_t i = 0; i < n; ++i) {
    if (!index.emplace(requests[i].request_id, i).second)
      return absl::InvalidArgumentError(
          absl::StrCat("request id ", requests[i].request_id, " appears twice in the batch"));
  }
  std::vector<std::optional<QueryResult>> out(n);
  std::vector<int> reuploads(n, 0);
  std::vector<size_t> pending(n);
  for (size_t i = 0; i < n; ++i) pending[i] = i;
  // Every round is one stream; a round ends the batch, or moves it on after
  // a broken stream (at most Tries() of them) or after re-uploads (at most
  // max_reuploads a request).
  int broken = 0;
  absl::Status last_break;
  while (!pending.empty()) {
    if (broken >= m.Tries()) return last_break;
    const int b = m.Pick();
    CollisionClient& c = *m.backends[b].client;
    auto stream = c.OpenStream(deadline);
    absl::Status st = stream.status();
    std::vector<size_t> not_found;
    bool replica_gone = false;
    if (stream.ok()) {
      // One writer thread; this thread reads.
      std::thread writer([&] {
        for (size_t i : pending) {
          const StreamRequest& r = requests[i];
          const bool sent =
              r.robot ? (*stream)->SendRobot(r.request_id, r.scene_id, r.robot_query, r.threshold)
                      : (*stream)->SendPoses(r.request_id, r.scene_id, r.object_id,
                                             r.poses_W.data(),
                                             static_cast<int64_t>(r.poses_W.size() / 12),
                                             r.threshold);
          if (!sent) return;  // the stream broke: Finish says why
        }
        (*stream)->WritesDone();
      });
      QueryResult res;
      while ((*stream)->Read(&res)) {
        auto it = index.find(res.request_id);
        if (it == index.end() || out[it->second]) continue;  // not ours, or a duplicate
        const size_t i = it->second;
        if (res.status.code() == absl::StatusCode::kNotFound) {
          not_found.push_back(i);
        } else if (Impl::ReplicaGone(res.status)) {
          replica_gone = true;  // answered by a replica on its way out: send again
          last_break = res.status;
        } else {
          out[i] = std::move(res);
        }
        res = QueryResult();
      }
      writer.join();
      st = (*stream)->Finish();
    }
    if (Impl::ReplicaGone(st)) {
      replica_gone = true;
      last_break = st;
    } else if (!st.ok()) {
      return st;
    }
    // Requests still without an answer: NOT_FOUND ones after a re-upload,
    // the rest (a broken stream) as they are.
    if (!not_found.empty() && !replica_gone) {
      std::set<std::string> ids;
      for (size_t i : not_found) {
        const StreamRequest& r = requests[i];
        if (++reuploads[i] > m.options.max_reuploads) continue;
        ids.insert(r.scene_id);
        ids.insert(r.robot ? r.robot_query.attached_object_id : r.object_id);
      }
      spdlog::warn("route key '{}': {} streamed requests answered NOT_FOUND on {}; uploading again",
                   m.key(), not_found.size(), c.options().target);
      const absl::Status up = m.Restore(std::vector<std::string>(ids.begin(), ids.end()), c, *this);
      if (!up.ok() && up.code() != absl::StatusCode::kNotFound) return up;
      for (size_t i : not_found) {
        if (reuploads[i] > m.options.max_reuploads || !up.ok()) {
          QueryResult r;
          r.request_id = requests[i].request_id;
          r.status = absl::NotFoundError(
              absl::StrCat("request ", r.request_id, ": its scene or object is not cached on ",
                           c.options().target, " and could not be uploaded again"));
          out[i] = std::move(r);
        }
      }
    }
    std::vector<size_t> next;
    for (size_t i : pending)
      if (!out[i]) next.push_back(i);
    if (replica_gone) {
      ++broken;
      m.resent += static_cast<int64_t>(next.size());
      m.ReplicaWentAway(b, last_break);
    }
    pending = std::move(next);
  }
  std::vector<QueryResult> results;
  results.reserve(n);
  for (auto& r : out) results.push_back(std::move(*r));
  return results;
}

absl::StatusOr<int> ReplicatedClient::DoRelease(const std::vector<std::string>& ids,
                                                std::vector<std::string>* not_found) {
  Forget(ids);
  return impl_->OnReplica<int>([&](CollisionClient& c) { return c.Release(ids, not_found); });
}

void ReplicatedClient::Forget(const std::vector<std::string>& ids) {
  std::lock_guard<std::mutex> lock(impl_->mu);
  for (const auto& id : ids) impl_->held.erase(id);
}

absl::StatusOr<ServerInfo> ReplicatedClient::DoGetServerInfo() {
  return impl_->OnReplica<ServerInfo>([](CollisionClient& c) { return c.GetServerInfo(); });
}

ReplicatedClient::Stats ReplicatedClient::stats() const {
  return Stats{impl_->reuploads.load(), impl_->failovers.load(), impl_->resent.load()};
}

std::string ReplicatedClient::CurrentTarget() const {
  return impl_->backends[impl_->Pick()].target;
}

}  // namespace scn::client
