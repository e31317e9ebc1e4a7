// scn_engine_bench: the in-process engine throughput that the served
// throughput is compared against. Same synthetic scene, object and poses as
// scn_loadtest (same seeds), same checker construction as scn_server; T
// threads each call ScorePoses on batches of B poses for D seconds, the way
// the batcher's workers do.
#include <atomic>
#include <chrono>
#include <cstdio>
#include <thread>
#include <vector>

#include "CLI/CLI.hpp"
#include "client/synthetic.h"
#include "core/common/stopwatch.h"
#include "server/checker_params.h"

int main(int argc, char** argv) {
  std::string checker_name = "point-distance", model;
  int threads = 2;
  int64_t batch = 4096, scene_points = 32768, object_points = 1024;
  double duration = 5;
  uint64_t seed = 7;
  int variants = 16;
  double clearance = 0.01;
  CLI::App app{"scn_engine_bench: in-process checker throughput"};
  app.add_option("--checker", checker_name)->capture_default_str();
  app.add_option("--model", model, "model file (learned)");
  app.add_option("--threads", threads, "concurrent engine calls (like --workers)")
      ->capture_default_str();
  app.add_option("-b,--batch", batch)->capture_default_str();
  app.add_option("-z,--duration", duration)->capture_default_str();
  app.add_option("--scene-points", scene_points)->capture_default_str();
  app.add_option("--object-points", object_points)->capture_default_str();
  app.add_option("--seed", seed, "as scn_loadtest --seed")->capture_default_str();
  app.add_option("--variants", variants)->capture_default_str();
  app.add_option("--pd-clearance", clearance)->capture_default_str();
  CLI11_PARSE(app, argc, argv);

  scn::service::ServerConfig config;
  config.checkers = {checker_name};
  config.model_path = model;
  config.pd_clearance = clearance;
  config.workers = threads;
  const scn::checkers::CheckerCatalogue& catalogue = scn::checkers::BuiltinCheckers();
  auto requests = scn::service::ResolveCheckerParams(config, catalogue);
  if (!requests.ok()) {
    std::fprintf(stderr, "error: %s\n", requests.status().ToString().c_str());
    return 2;
  }
  auto created =
      catalogue.Create(checker_name, requests->params.at(checker_name), requests->env);
  if (!created.ok()) {
    std::fprintf(stderr, "error: %s\n", created.status().ToString().c_str());
    return 1;
  }
  const scn::CollisionChecker& checker = *created->checker;
  const scn::PointCloud scene = scn::client::SyntheticTableScene(scene_points, seed);
  const scn::PointCloud object = scn::client::SyntheticBoxObject(object_points);
  auto se = checker.EncodeScene(scene.data(), scene.rows());
  auto oe = checker.EncodeObject(object.data(), object.rows());
  if (!se.ok() || !oe.ok()) {
    std::fprintf(stderr, "error: encoding failed\n");
    return 1;
  }
  std::vector<std::vector<float>> poses;
  for (int v = 0; v < variants; ++v)
    poses.push_back(scn::client::RandomPoses(batch, seed * 1000 + v));

  std::atomic<int64_t> rows{0}, calls{0};
  const auto t0 = std::chrono::steady_clock::now();
  const auto end = t0 + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                            std::chrono::duration<double>(duration));
  std::vector<std::thread> pool;
  for (int t = 0; t < threads; ++t) {
    pool.emplace_back([&, t] {
      std::vector<float> p(batch);
      std::vector<uint8_t> f(batch);
      for (int64_t k = t; std::chrono::steady_clock::now() < end; k += threads) {
        if (!checker.ScorePoses(**se, **oe, poses[k % variants].data(), batch, p.data(), f.data())
                 .ok())
          return;
        rows += batch;
        ++calls;
      }
    });
  }
  for (auto& th : pool) th.join();
  const double secs = scn::SecondsSince(t0);
  std::printf(
      "scn_engine_bench: %s, %d threads, batch %lld: %.0f poses/s (%lld calls, %.2f ms "
      "per call)\n",
      checker_name.c_str(), threads, (long long)batch, rows / secs, (long long)calls.load(),
      1e3 * secs * threads / std::max<int64_t>(1, calls.load()));
  return 0;
}
