// scn_client: the command-line client of the collision service.
//
//   scn_client info | health
//   scn_client upload-scene cloud.ply|cloud.pcd [--x-wm 12 numbers] [--checker NAME]
//   scn_client upload-object cloud.ply|cloud.pcd [--checker NAME]
//   scn_client query --scene ID --object ID --poses poses.csv|poses.json [--stream --batch N]
//   scn_client robot --scene ID --configs configs.csv [--attached ID --x-ho 12 numbers]
//   scn_client release ID...
//   scn_client demo        synthetic scene and object, streamed queries, a timed summary
//
// Connection flags go before the subcommand; SCN_TARGET and SCN_TOKEN work
// as well.
#include <algorithm>
#include <chrono>
#include <fstream>
#include <cstdio>
#include <iostream>
#include <map>
#include <string>
#include <vector>

#include "CLI/CLI.hpp"
#include "client/cloud_io.h"
#include "client/collision_client.h"
#include "client/synthetic.h"
#include "core/geometry/pose_rows.h"
#include "nlohmann/json.hpp"

namespace {

using scn::client::CollisionClient;
using scn::client::QueryResult;

int Fail(const absl::Status& st) {
  std::fprintf(stderr, "error: %s\n", st.ToString().c_str());
  return 1;
}

absl::StatusOr<scn::Pose> PoseFromValues(const std::vector<double>& v, const char* flag) {
  if (v.size() != 12 && v.size() != 16 && v.size() != 7)
    return absl::InvalidArgumentError(
        std::string(flag) +
        " needs 12 (R row-major, t), 16 (4x4) or 7 (x y z qw qx qy qz) numbers");
  auto rows = scn::client::PosesFromRows({v});
  if (!rows.ok()) return rows.status();
  absl::Status st = scn::ValidatePoses(rows->data(), 1, 1);
  if (!st.ok())
    return absl::InvalidArgumentError(std::string(flag) + ": " + std::string(st.message()));
  return scn::PoseFromRow12(rows->data());
}

void PrintUpload(const scn::client::UploadResult& r, bool json) {
  if (json) {
    nlohmann::json j = {{"id", r.id},
                        {"cache_hit", r.cache_hit},
                        {"checker", r.checker},
                        {"points_in", r.points_in},
                        {"points_kept", r.points_kept},
                        {"points_outside", r.points_outside},
                        {"encode_seconds", r.encode_seconds},
                        {"bytes", r.bytes}};
    std::cout << j.dump(2) << "\n";
    return;
  }
  std::printf("%s\n", r.id.c_str());
  std::fprintf(stderr,
               "checker %s, %s, %lld points in, %lld kept, %lld outside the volume, encoded in "
               "%.2f ms, %lld bytes\n",
               r.checker.c_str(), r.cache_hit ? "cache hit" : "new", (long long)r.points_in,
               (long long)r.points_kept, (long long)r.points_outside, r.encode_seconds * 1e3,
               (long long)r.bytes);
}

void PrintResults(const std::vector<QueryResult>& results, bool robot, bool json) {
  if (json) {
    nlohmann::json all = nlohmann::json::array();
    for (const auto& r : results) {
      nlohmann::json j = {{"request_id", r.request_id},       {"threshold", r.threshold},
                          {"probabilities", r.probabilities}, {"collision", r.collision},
                          {"out_of_volume", r.out_of_volume}, {"queue_us", r.timing.queue_us},
                          {"compute_us", r.timing.compute_us}};
      if (robot) {
        j["self_collision"] = r.self_collision;
        j["within_limits"] = r.within_limits;
        if (r.num_links > 0) {
          j["num_links"] = r.num_links;
          j["link_probabilities"] = r.link_probabilities;
        }
      }
      all.push_back(j);
    }
    std::cout << all.dump(2) << "\n";
    return;
  }
  std::printf(robot ? "%-8s %-11s %-9s %-13s %-14s %s\n" : "%-8s %-11s %-9s %s\n", "index",
              "probability", "collision", "out_of_volume", "self_collision", "within_limits");
  int64_t index = 0, colliding = 0, outside = 0;
  for (const auto& r : results) {
    for (size_t i = 0; i < r.probabilities.size(); ++i, ++index) {
      colliding += r.collision[i];
      outside += r.out_of_volume[i];
      if (robot)
        std::printf("%-8lld %-11.4f %-9d %-13d %-14d %d\n", (long long)index, r.probabilities[i],
                    r.collision[i], r.out_of_volume[i], r.self_collision[i], r.within_limits[i]);
      else
        std::printf("%-8lld %-11.4f %-9d %d\n", (long long)index, r.probabilities[i],
                    r.collision[i], r.out_of_volume[i]);
    }
  }
  std::fprintf(stderr, "%lld %s, %lld in collision, %lld out of volume\n", (long long)index,
               robot ? "configurations" : "poses", (long long)colliding, (long long)outside);
}

}  // namespace

int main(int argc, char** argv) {
  CLI::App app{"scn_client: query the SceneCollisionNet collision service"};
  app.require_subcommand(1);
  scn::client::ClientOptions opt;
  int64_t deadline_ms = 30000;
  bool json = false;
  app.add_option("--service,--target", opt.target,
                 "collision service host:port (--target: the old spelling)")
      ->envname("SCN_TARGET")
      ->capture_default_str();
  app.add_option("--token", opt.auth_token, "bearer token")->envname("SCN_TOKEN");
  app.add_option("--route-key", opt.route_key, "x-scn-route-key metadata for load balancers")
      ->envname("SCN_ROUTE_KEY");
  app.add_flag("--tls", opt.tls, "use TLS");
  app.add_option("--tls-ca", opt.tls_ca_file, "PEM root certificates (implies --tls)");
  app.add_option("--tls-server-name", opt.tls_server_name, "certificate name to expect");
  app.add_option("--deadline-ms", deadline_ms, "per-call deadline")->capture_default_str();
  app.add_flag("--json", json, "print JSON");

  auto* info = app.add_subcommand("info", "server, checkers, limits and cache");
  auto* health = app.add_subcommand("health", "grpc.health.v1 status");

  std::string file, checker;
  std::vector<double> x_wm;
  auto* up_scene = app.add_subcommand("upload-scene", "upload a scene cloud (PLY or PCD)");
  up_scene->add_option("file", file, "cloud file")->required()->check(CLI::ExistingFile);
  up_scene->add_option("--x-wm", x_wm, "pose of the scene volume in your world frame");
  up_scene->add_option("--checker", checker, "checker (default: the server's)");
  auto* up_object = app.add_subcommand("upload-object", "upload an object cloud (PLY or PCD)");
  up_object->add_option("file", file, "cloud file")->required()->check(CLI::ExistingFile);
  up_object->add_option("--checker", checker, "checker (default: the server's)");

  std::string scene, object, poses_file, configs_file, attached;
  std::optional<float> threshold;
  float threshold_value = -1;
  bool stream = false, links = false, no_self = false;
  int64_t batch = 4096;
  std::vector<double> x_ho;
  auto* query = app.add_subcommand("query", "score object poses from a CSV or JSON file");
  query->add_option("--scene", scene, "scene id")->required();
  query->add_option("--object", object, "object id")->required();
  query->add_option("--poses", poses_file, "poses file")->required()->check(CLI::ExistingFile);
  query->add_option("--threshold", threshold_value, "collision threshold (default: checker's)");
  query->add_flag("--stream", stream, "send over StreamQuery in --batch sized requests");
  query->add_option("--batch", batch, "poses per streamed request")->capture_default_str();

  auto* robot = app.add_subcommand("robot", "score Franka Panda configurations");
  robot->add_option("--scene", scene, "scene id")->required();
  robot->add_option("--configs", configs_file, "7 joints (+ opening) per row")
      ->required()
      ->check(CLI::ExistingFile);
  robot->add_option("--attached", attached, "object id held in the hand");
  robot->add_option("--x-ho", x_ho, "attached object's pose in the hand frame");
  robot->add_option("--threshold", threshold_value, "collision threshold");
  robot->add_flag("--links", links, "print per-link probabilities too");
  robot->add_flag("--no-self-collision", no_self, "skip the self-collision check");

  std::vector<std::string> ids;
  auto* release = app.add_subcommand("release", "drop scenes or objects from the cache");
  release->add_option("ids", ids, "ids")->required();

  int64_t demo_requests = 200, demo_scene_points = 32768, demo_object_points = 1024;
  auto* demo = app.add_subcommand("demo", "upload a generated scene and object, stream queries");
  demo->add_option("--requests", demo_requests, "streamed requests")->capture_default_str();
  demo->add_option("--batch", batch, "poses per request")->capture_default_str();
  demo->add_option("--scene-points", demo_scene_points)->capture_default_str();
  demo->add_option("--object-points", demo_object_points)->capture_default_str();
  demo->add_option("--checker", checker, "checker (default: the server's)");
  std::string demo_scene_file, demo_object_file, demo_poses_file, demo_labels_file;
  demo->add_option("--scene-file", demo_scene_file, "scene cloud (PLY/PCD) instead of a synthetic one");
  demo->add_option("--object-file", demo_object_file, "object cloud (PLY/PCD) instead of a box");
  demo->add_option("--poses-file", demo_poses_file, "poses to stream (CSV/JSON) instead of random ones");
  demo->add_option("--labels-file", demo_labels_file,
                   "ground-truth labels (one 0/1 per line, same order as --poses-file): "
                   "prints the served answers' accuracy");

  CLI11_PARSE(app, argc, argv);
  if (!opt.tls_ca_file.empty()) opt.tls = true;
  opt.deadline = std::chrono::milliseconds(deadline_ms);
  if (threshold_value >= 0) threshold = threshold_value;

  auto client_or = CollisionClient::Connect(opt);
  if (!client_or.ok()) return Fail(client_or.status());
  CollisionClient& client = **client_or;

  if (*info) {
    auto r = client.GetServerInfo();
    if (!r.ok()) return Fail(r.status());
    std::printf("server %s, api %s, grpc %s, protobuf %s, up %.0f s%s%s\n",
                r->server_version.c_str(), r->api_version.c_str(), r->grpc_version.c_str(),
                r->protobuf_version.c_str(), r->uptime_seconds, r->tls ? ", TLS" : "",
                r->auth_required ? ", token required" : "");
    for (const auto& c : r->checkers) {
      std::printf("checker %s%s: %s; exact=%d probabilistic=%d threshold=%.2f robot=%d\n",
                  c.name.c_str(), c.name == r->default_checker ? " (default)" : "",
                  c.description.c_str(), c.exact, c.probabilistic, c.default_threshold,
                  c.robot_queries);
      for (const auto& [k, v] : c.metadata) std::printf("  %s = %s\n", k.c_str(), v.c_str());
    }
    std::printf(
        "limits: %lld points/cloud, %lld poses/request, %lld configs/request, %lld "
        "bytes/message; batches of %lld poses within %lld us\n",
        (long long)r->max_cloud_points, (long long)r->max_poses_per_request,
        (long long)r->max_configs_per_request, (long long)r->max_message_bytes,
        (long long)r->max_batch_poses, (long long)r->max_batch_delay_us);
    std::printf("cache: %lld entries, %lld of %lld bytes, %lld hits, %lld misses, %lld evictions\n",
                (long long)r->cache_entries, (long long)r->cache_bytes,
                (long long)r->cache_budget_bytes, (long long)r->cache_hits,
                (long long)r->cache_misses, (long long)r->cache_evictions);
    return 0;
  }
  if (*health) {
    auto r = client.Health();
    if (!r.ok()) return Fail(r.status());
    std::printf("%s\n", r->c_str());
    return *r == "SERVING" ? 0 : 2;
  }
  if (*up_scene || *up_object) {
    auto cloud = scn::client::LoadCloudFile(file);
    if (!cloud.ok()) return Fail(cloud.status());
    absl::StatusOr<scn::client::UploadResult> r;
    if (*up_scene) {
      std::optional<scn::Pose> X_WM;
      if (!x_wm.empty()) {
        auto p = PoseFromValues(x_wm, "--x-wm");
        if (!p.ok()) return Fail(p.status());
        X_WM = *p;
      }
      r = client.UploadScene(cloud->data(), cloud->rows(), X_WM ? &*X_WM : nullptr, checker);
    } else {
      r = client.UploadObject(cloud->data(), cloud->rows(), checker);
    }
    if (!r.ok()) return Fail(r.status());
    PrintUpload(*r, json);
    return 0;
  }
  if (*query) {
    auto poses = scn::client::LoadPosesFile(poses_file);
    if (!poses.ok()) return Fail(poses.status());
    const int64_t n = static_cast<int64_t>(poses->size() / 12);
    std::vector<QueryResult> results;
    if (!stream) {
      auto r = client.QueryPoses(scene, object, poses->data(), n, threshold);
      if (!r.ok()) return Fail(r.status());
      results.push_back(std::move(*r));
    } else {
      auto s = client.OpenStream();
      if (!s.ok()) return Fail(s.status());
      const int64_t b = std::max<int64_t>(1, batch);
      int64_t sent = 0;
      for (int64_t start = 0; start < n; start += b, ++sent)
        if (!(*s)->SendPoses(sent, scene, object, poses->data() + 12 * start,
                             std::min(b, n - start), threshold))
          break;
      (*s)->WritesDone();
      results.resize(sent);
      QueryResult r;
      while ((*s)->Read(&r)) {
        if (!r.status.ok()) return Fail(r.status);
        results[r.request_id] = std::move(r);
      }
      absl::Status st = (*s)->Finish();
      if (!st.ok()) return Fail(st);
    }
    PrintResults(results, false, json);
    return 0;
  }
  if (*robot) {
    scn::client::RobotQuery rq;
    auto joints = scn::client::LoadConfigsFile(configs_file, &rq.openings);
    if (!joints.ok()) return Fail(joints.status());
    rq.joints = std::move(*joints);
    rq.return_links = links;
    rq.self_collision = !no_self;
    if (!attached.empty()) {
      rq.attached_object_id = attached;
      auto p = PoseFromValues(x_ho, "--x-ho");
      if (!p.ok()) return Fail(p.status());
      rq.X_HO = *p;
    }
    auto r = client.QueryRobot(scene, rq, threshold);
    if (!r.ok()) return Fail(r.status());
    PrintResults({*r}, true, json);
    return 0;
  }
  if (*release) {
    std::vector<std::string> missing;
    auto r = client.Release(ids, &missing);
    if (!r.ok()) return Fail(r.status());
    std::printf("released %d\n", *r);
    for (const auto& id : missing) std::printf("not cached: %s\n", id.c_str());
    return 0;
  }
  if (*demo) {
    using Clock = std::chrono::steady_clock;
    auto ms = [](Clock::time_point a, Clock::time_point b) {
      return std::chrono::duration<double, std::milli>(b - a).count();
    };
    const auto t0 = Clock::now();
    scn::PointCloud scene_cloud, object_cloud;
    if (!demo_scene_file.empty()) {
      auto c = scn::client::LoadCloudFile(demo_scene_file);
      if (!c.ok()) return Fail(c.status());
      scene_cloud = std::move(*c);
    } else {
      scene_cloud = scn::client::SyntheticTableScene(demo_scene_points);
    }
    if (!demo_object_file.empty()) {
      auto c = scn::client::LoadCloudFile(demo_object_file);
      if (!c.ok()) return Fail(c.status());
      object_cloud = std::move(*c);
    } else {
      object_cloud = scn::client::SyntheticBoxObject(demo_object_points);
    }
    std::vector<float> file_poses;
    std::vector<int> labels;
    if (!demo_poses_file.empty()) {
      auto p = scn::client::LoadPosesFile(demo_poses_file);
      if (!p.ok()) return Fail(p.status());
      file_poses = std::move(*p);
      if (file_poses.empty()) return Fail(absl::InvalidArgumentError("no poses in " + demo_poses_file));
    }
    if (!demo_labels_file.empty()) {
      std::ifstream in(demo_labels_file);
      if (!in) return Fail(absl::NotFoundError("cannot open " + demo_labels_file));
      for (int v; in >> v;) labels.push_back(v != 0);
      if (labels.size() * 12 != file_poses.size())
        return Fail(absl::InvalidArgumentError("--labels-file must hold one label per pose"));
    }
    auto s = client.UploadScene(scene_cloud.data(), scene_cloud.rows(), nullptr, checker);
    if (!s.ok()) return Fail(s.status());
    auto o = client.UploadObject(object_cloud.data(), object_cloud.rows(), checker);
    if (!o.ok()) return Fail(o.status());
    const auto t1 = Clock::now();
    std::printf("scene  %s: %lld points, %lld kept, encoded in %.2f ms (%s)\n", s->id.c_str(),
                (long long)s->points_in, (long long)s->points_kept, s->encode_seconds * 1e3,
                s->cache_hit ? "cache hit" : "new");
    std::printf("object %s: %lld points, encoded in %.2f ms (%s)\n", o->id.c_str(),
                (long long)o->points_in, o->encode_seconds * 1e3,
                o->cache_hit ? "cache hit" : "new");
    const int64_t b = std::max<int64_t>(1, batch);
    const std::vector<float> poses = file_poses.empty() ? scn::client::RandomPoses(b * 8) : file_poses;
    const int64_t pose_count = static_cast<int64_t>(poses.size() / 12);
    if (!file_poses.empty()) demo_requests = (pose_count + b - 1) / b;
    int64_t agree = 0, compared = 0, total_poses = 0;
    auto stream_or = client.OpenStream();
    if (!stream_or.ok()) return Fail(stream_or.status());
    auto& st = *stream_or;
    std::vector<Clock::time_point> sent(demo_requests);
    std::vector<double> latency_ms;
    int64_t colliding = 0, outside = 0, answered = 0, errors = 0;
    double queue_us = 0, compute_us = 0;
    const int window = 8;  // requests in flight
    int64_t next = 0;
    const auto q0 = Clock::now();
    auto send = [&] {
      sent[next] = Clock::now();
      if (file_poses.empty()) {
        st->SendPoses(next, s->id, o->id, poses.data() + 12 * b * (next % 8), b);
      } else {
        const int64_t first = next * b, count = std::min(b, pose_count - first);
        st->SendPoses(next, s->id, o->id, poses.data() + 12 * first, count);
      }
      ++next;
    };
    while (next < demo_requests && next < window) send();
    QueryResult r;
    while (answered + errors < demo_requests && st->Read(&r)) {
      latency_ms.push_back(ms(sent[r.request_id], Clock::now()));
      if (!r.status.ok()) {
        ++errors;
      } else {
        ++answered;
        total_poses += static_cast<int64_t>(r.collision.size());
        for (size_t i = 0; i < r.collision.size(); ++i) {
          colliding += r.collision[i];
          outside += r.out_of_volume[i];
          const size_t k = static_cast<size_t>(r.request_id * b) + i;
          if (k < labels.size() && !r.out_of_volume[i]) {
            ++compared;
            agree += (r.collision[i] != 0) == (labels[k] != 0);
          }
        }
        queue_us += r.timing.queue_us;
        compute_us += r.timing.compute_us;
      }
      if (next < demo_requests) send();
    }
    st->WritesDone();
    while (st->Read(&r)) {
    }
    absl::Status fin = st->Finish();
    const auto q1 = Clock::now();
    if (!fin.ok()) return Fail(fin);
    std::sort(latency_ms.begin(), latency_ms.end());
    auto pct = [&](double p) {
      return latency_ms.empty() ? 0.0
                                : latency_ms[std::min(latency_ms.size() - 1,
                                                      static_cast<size_t>(p * latency_ms.size()))];
    };
    const double secs = ms(q0, q1) / 1e3;
    std::printf("streamed %lld requests x %lld poses in %.3f s: %.0f poses/s, %lld errors\n",
                (long long)demo_requests, (long long)b, secs,
                (file_poses.empty() ? answered * b : pose_count) / secs,
                (long long)errors);
    std::printf("collision %lld, out of volume %lld, free %lld\n", (long long)colliding,
                (long long)outside, (long long)(total_poses - colliding - outside));
    std::printf(
        "latency ms: p50 %.3f  p90 %.3f  p99 %.3f  max %.3f; server queue %.0f us, "
        "compute %.0f us per request on average\n",
        pct(0.5), pct(0.9), pct(0.99), latency_ms.empty() ? 0 : latency_ms.back(),
        answered ? queue_us / answered : 0, answered ? compute_us / answered : 0);
    if (compared > 0)
      std::printf("agreement with ground-truth labels: %.2f%% of %lld scored poses\n",
                  100.0 * agree / compared, (long long)compared);
    std::printf("upload %.1f ms, total %.1f ms\n", ms(t0, t1), ms(t0, Clock::now()));
    (void)client.Release({s->id, o->id});
    return errors == 0 ? 0 : 1;
  }
  return 0;
}
