// Data subcommands: generate, inspect, render, bench-data, demo.
#include <algorithm>
#include <array>
#include <cstdio>
#include <filesystem>
#include <map>
#include <memory>
#include <numeric>

#include <nlohmann/json.hpp>

#include "absl/strings/numbers.h"
#include "absl/strings/str_format.h"
#include "core/benchmarks/query_pairs.h"
#include "core/common/key_value.h"
#include "core/common/parallel_for.h"
#include "core/common/png_writer.h"
#include "core/common/progress.h"
#include "core/common/stopwatch.h"
#include "core/planning/query_log.h"
#include "core/geometry/mesh_io.h"
#include "core/world/dataset.h"
#include "core/world/label_check.h"
#include "core/world/pictures.h"
#include "core/world/queries.h"
#include "core/world/workcell_layout.h"
#include "tools/scn/commands.h"
#include "tools/scn/world_flags.h"

namespace scn::tools {
namespace fs = std::filesystem;
namespace {

int Fail(const absl::Status& status) {
  std::fprintf(stderr, "error: %s\n", std::string(status.message()).c_str());
  return kExitError;
}

// Prints a result and, with a path, also writes it there.
int PrintJson(const nlohmann::json& j, const std::string& path) {
  std::printf("%s\n", j.dump(2).c_str());
  if (path.empty()) return kExitOk;
  FILE* f = std::fopen(path.c_str(), "w");
  if (!f) return Fail(absl::PermissionDeniedError("cannot write " + path));
  std::fprintf(f, "%s\n", j.dump(2).c_str());
  std::fclose(f);
  return kExitOk;
}

// ---- generate ---------------------------------------------------------------
struct GenerateArgs {
  WorldFlags world;
  GenerateOptions gen;
};

int RunGenerate(const GenerateArgs& a) {
  auto generator = MakeGenerator(a.world, a.gen.seed);
  if (!generator.ok()) return Fail(generator.status());
  auto st = GenerateDataset(**generator, a.gen, WorldFlagsJson(a.world));
  if (!st.ok()) return Fail(st);
  std::printf("wrote %lld pairs to %s\n", static_cast<long long>(a.gen.num_pairs),
              a.gen.out_dir.c_str());
  return kExitOk;
}

// ---- inspect ----------------------------------------------------------------
int RunInspect(const std::string& path, bool json_out) {
  auto info = ScanDataset(path);
  if (!info.ok()) return Fail(info.status());
  auto source = OpenDataset(path);
  if (!source.ok()) return Fail(source.status());
  struct CategoryStats {
    int64_t pairs = 0, queries = 0, collisions = 0;
  };
  std::map<std::string, CategoryStats> by_category;
  int64_t pairs = 0, queries = 0, collisions = 0, scene_points = 0, object_points = 0,
          scene_objects = 0;
  for (;;) {
    auto p = (*source)->Next();
    if (!p.ok()) {
      if (absl::IsOutOfRange(p.status())) break;
      return Fail(p.status());
    }
    const int64_t c = std::accumulate(p->labels.begin(), p->labels.end(), int64_t{0});
    ++pairs;
    queries += p->labels.size();
    collisions += c;
    scene_points += p->scene_cloud_M.rows();
    object_points += p->object_cloud_Q.rows();
    scene_objects += p->num_scene_objects;
    auto& cs = by_category[CategoryName(p->object_category)];
    ++cs.pairs;
    cs.queries += p->labels.size();
    cs.collisions += c;
  }
  const double np = std::max<int64_t>(1, pairs);
  nlohmann::json j;
  j["path"] = path;
  j["shards"] = info->shards.size();
  j["pairs"] = pairs;
  j["queries"] = queries;
  j["collision_rate"] = queries ? double(collisions) / queries : 0.0;
  j["mean_scene_points"] = scene_points / np;
  j["mean_object_points"] = object_points / np;
  j["mean_scene_objects"] = scene_objects / np;
  for (const auto& [name, cs] : by_category) {
    j["categories"][name] = {{"pairs", cs.pairs},
                             {"collision_rate", cs.queries ? double(cs.collisions) / cs.queries : 0.0}};
  }
  if (json_out) {
    std::printf("%s\n", j.dump(2).c_str());
    return kExitOk;
  }
  std::printf("dataset      %s (%zu shards)\n", path.c_str(), info->shards.size());
  std::printf("pairs        %lld\n", static_cast<long long>(pairs));
  std::printf("queries      %lld (%.1f%% in collision)\n", static_cast<long long>(queries),
              100.0 * j["collision_rate"].get<double>());
  std::printf("scene cloud  %.0f points, %.1f objects per scene\n", scene_points / np,
              scene_objects / np);
  std::printf("object cloud %.0f points\n", object_points / np);
  std::printf("%-14s %8s %12s\n", "query object", "pairs", "collision");
  for (const auto& [name, cs] : by_category)
    std::printf("%-14s %8lld %11.1f%%\n", name.c_str(), static_cast<long long>(cs.pairs),
                cs.queries ? 100.0 * cs.collisions / cs.queries : 0.0);
  return kExitOk;
}

// ---- render -----------------------------------------------------------------
struct RenderArgs {
  WorldFlags world;
  std::string data;
  int64_t pair = 0;
  uint64_t seed = 1;
  std::string out = "pair";
};

absl::Status WritePictures(const GeneratedPair* g, const PairSample& pair, const std::string& out,
                           std::vector<std::string>* written) {
  Camera camera;
  camera.X_WC = pair.X_MC;
  if (g) {
    auto st = WritePng(out + "_depth.png", DepthToImage(g->scene_depth));
    if (!st.ok()) return st;
    written->push_back(out + "_depth.png");
    // Sampled query objects (robot links, full clouds) have no render.
    if (g->object_depth.width > 0) {
      st = WritePng(out + "_object_depth.png", DepthToImage(g->object_depth));
      if (!st.ok()) return st;
      written->push_back(out + "_object_depth.png");
    }
  }
  auto st = WritePng(out + "_queries.png", DrawPairPicture(pair, camera));
  if (!st.ok()) return st;
  written->push_back(out + "_queries.png");
  return absl::OkStatus();
}

int RunRender(const RenderArgs& a) {
  std::vector<std::string> written;
  if (!a.data.empty()) {
    auto info = ScanDataset(a.data);
    if (!info.ok()) return Fail(info.status());
    if (a.pair >= info->num_pairs)
      return Fail(absl::OutOfRangeError(absl::StrFormat("--pair %d: %s holds %d pairs", a.pair,
                                                        a.data, info->num_pairs)));
    // Only the shard that holds the pair is decoded.
    size_t shard = 0;
    int64_t index = a.pair;
    while (index >= static_cast<int64_t>(info->shard_sizes[shard])) index -= info->shard_sizes[shard++];
    auto reader = ShardReader::Open(info->shards[shard]);
    if (!reader.ok()) return Fail(reader.status());
    auto p = (*reader)->Read(static_cast<size_t>(index));
    if (!p.ok()) return Fail(p.status());
    auto st = WritePictures(nullptr, *p, a.out, &written);
    if (!st.ok()) return Fail(st);
  } else {
    auto generator = MakeGenerator(a.world, a.seed);
    if (!generator.ok()) return Fail(generator.status());
    auto g = (*generator)->Generate(static_cast<uint64_t>(a.pair));
    if (!g.ok()) return Fail(g.status());
    auto st = WritePictures(&*g, g->sample, a.out, &written);
    if (!st.ok()) return Fail(st);
  }
  for (const auto& w : written) std::printf("wrote %s\n", w.c_str());
  return kExitOk;
}

// ---- bench-data -------------------------------------------------------------
struct BenchArgs {
  WorldFlags world;
  int pairs = 40;
  int threads = 0;
  uint64_t seed = 7;
  std::string json;
};

int RunBenchData(const BenchArgs& a) {
  auto generator = MakeGenerator(a.world, a.seed);
  if (!generator.ok()) return Fail(generator.status());
  const int threads = ResolveThreads(a.threads);
  // Warm-up pair (first-touch allocations, Embree device start).
  if (auto w = (*generator)->Generate(1u << 30); !w.ok()) return Fail(w.status());
  std::vector<double> per_pair(a.pairs), stage[4];
  for (auto& s : stage) s.resize(a.pairs);
  std::atomic<int64_t> queries{0};
  const auto t0 = SteadyClock::now();
  // One pair a chunk; the first failing pair stops the run.
  const absl::Status error = ParallelFor(a.pairs, 1, threads, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      const auto s = SteadyClock::now();
      auto g = (*generator)->Generate(static_cast<uint64_t>(i));
      per_pair[i] = SecondsSince(s);
      if (!g.ok()) return g.status();
      queries += g->sample.labels.size();
      stage[0][i] = g->seconds_scene;
      stage[1][i] = g->seconds_render;
      stage[2][i] = g->seconds_object;
      stage[3][i] = g->seconds_labels;
    }
    return absl::OkStatus();
  });
  const double wall = SecondsSince(t0);
  if (!error.ok()) return Fail(error);
  auto median = [](std::vector<double> v) {
    std::sort(v.begin(), v.end());
    return v.empty() ? 0.0 : v[v.size() / 2];
  };
  nlohmann::json j;
  j["pairs"] = a.pairs;
  j["threads"] = threads;
  j["queries_per_pair"] = a.pairs ? queries.load() / a.pairs : 0;
  j["wall_seconds"] = wall;
  j["pairs_per_second"] = a.pairs / wall;
  j["pairs_per_second_per_thread"] = a.pairs / wall / threads;
  j["median_seconds_per_pair"] = median(per_pair);
  j["median_stage_seconds"] = {{"scene", median(stage[0])},
                               {"render_scene", median(stage[1])},
                               {"query_object", median(stage[2])},
                               {"labels", median(stage[3])}};
  return PrintJson(j, a.json);
}

// ---- check-labels -----------------------------------------------------------
struct CheckArgs {
  WorldFlags world;
  int pairs = 20;
  int queries_per_pair = 100;
  int threads = 0;
  uint64_t seed = 99;
  double margin = 0.005;
  double spacing = 0.002;
  std::string json;
};

int RunCheckLabels(CheckArgs a) {
  a.world.store_scene_meshes = true;
  auto generator = MakeGenerator(a.world, a.seed);
  if (!generator.ok()) return Fail(generator.status());
  const int threads = ResolveThreads(a.threads);
  LabelCheckOptions o;
  o.margin = a.margin;
  o.point_spacing = a.spacing;
  std::vector<LabelCheckResult> results(a.pairs);
  ProgressBar bar(a.pairs, "check-labels");
  const absl::Status error = ParallelFor(a.pairs, 1, threads, [&](int64_t b, int64_t e) {
    for (int64_t i = b; i < e; ++i) {
      auto g = (*generator)->Generate(static_cast<uint64_t>(i));
      if (!g.ok()) return g.status();
      Rng rng(Rng::Mix(a.seed, 1000 + i));
      std::vector<int64_t> idx;
      for (int k = 0; k < a.queries_per_pair; ++k)
        idx.push_back(rng.UniformInt(0, g->sample.poses.rows() - 1));
      results[i] = CheckLabels(g->sample, idx, o);
      bar.Advance();
    }
    return absl::OkStatus();
  });
  bar.Finish();
  if (!error.ok()) return Fail(error);
  LabelCheckResult total;
  for (const auto& r : results) {
    total.queries += r.queries;
    total.near_contact += r.near_contact;
    total.agree += r.agree;
    total.disagree += r.disagree;
  }
  nlohmann::json j;
  j["pairs"] = a.pairs;
  j["queries_examined"] = total.queries;
  j["near_contact_skipped"] = total.near_contact;
  j["compared"] = total.agree + total.disagree;
  j["agree"] = total.agree;
  j["disagree"] = total.disagree;
  j["agreement"] = total.agree + total.disagree > 0
                       ? double(total.agree) / double(total.agree + total.disagree)
                       : 0.0;
  j["margin_m"] = a.margin;
  j["point_spacing_m"] = a.spacing;
  return PrintJson(j, a.json);
}

// ---- demo -------------------------------------------------------------------
struct DemoArgs {
  WorldFlags world;
  uint64_t seed = 2021;
  std::string out = "demo";
  int show = 12;
};

int RunDemo(const DemoArgs& a) {
  std::error_code ec;
  fs::create_directories(a.out, ec);
  auto generator = MakeGenerator(a.world, a.seed);
  if (!generator.ok()) return Fail(generator.status());
  const auto t0 = SteadyClock::now();
  auto g = (*generator)->Generate(0);
  if (!g.ok()) return Fail(g.status());
  const double secs = SecondsSince(t0);
  const PairSample& p = g->sample;
  std::vector<std::string> written;
  auto st = WritePictures(&*g, p, (fs::path(a.out) / "pair").string(), &written);
  if (!st.ok()) return Fail(st);
  const int64_t collisions = std::accumulate(p.labels.begin(), p.labels.end(), int64_t{0});
  const TableLayout table;  // the dataset scenes' (SceneOptions' defaults)
  std::printf("scene: %d objects on a %.1f x %.1f m table, camera at (%.2f, %.2f, %.2f) m\n",
              p.num_scene_objects, table.size_x_m, table.size_y_m, p.X_MC.translation().x(),
              p.X_MC.translation().y(), p.X_MC.translation().z());
  std::printf("scene cloud: %lld points; query object: %s (%s), %lld points\n",
              static_cast<long long>(p.scene_cloud_M.rows()), p.object_name.c_str(),
              CategoryName(p.object_category), static_cast<long long>(p.object_cloud_Q.rows()));
  std::printf("queries: %zu poses on %d trajectories, %lld in collision (%.1f%%), made in %.3f s\n",
              p.labels.size(), a.world.trajectories, static_cast<long long>(collisions),
              100.0 * collisions / std::max<size_t>(1, p.labels.size()), secs);
  std::printf("%6s %8s %8s %8s %8s %8s %8s %8s  %s\n", "query", "x", "y", "z", "qw", "qx", "qy",
              "qz", "label");
  const int64_t stride = std::max<int64_t>(1, p.poses.rows() / std::max(1, a.show));
  for (int64_t i = 0; i < p.poses.rows() && i / stride < a.show; i += stride) {
    std::printf("%6lld %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f %8.3f  %s\n", static_cast<long long>(i),
                p.poses(i, 0), p.poses(i, 1), p.poses(i, 2), p.poses(i, 3), p.poses(i, 4),
                p.poses(i, 5), p.poses(i, 6), p.labels[i] ? "collision" : "free");
  }
  // The pair as files, for the collision service's client demo: clouds as
  // PLY, poses as CSV rows [R row-major | t] placing the object cloud's
  // frame, and the FCL labels.
  const std::string scene_ply = (fs::path(a.out) / "scene_cloud.ply").string();
  const std::string object_ply = (fs::path(a.out) / "object_cloud.ply").string();
  if (auto s1 = SavePointCloudPly(scene_ply, p.scene_cloud_M); !s1.ok()) return Fail(s1);
  if (auto s2 = SavePointCloudPly(object_ply, p.object_cloud_Q); !s2.ok()) return Fail(s2);
  written.push_back(scene_ply);
  written.push_back(object_ply);
  {
    const std::string poses_csv = (fs::path(a.out) / "poses.csv").string();
    const std::string labels_txt = (fs::path(a.out) / "labels.txt").string();
    FILE* fp = std::fopen(poses_csv.c_str(), "w");
    FILE* fl = std::fopen(labels_txt.c_str(), "w");
    if (!fp || !fl) {
      if (fp) std::fclose(fp);
      if (fl) std::fclose(fl);
      return Fail(absl::PermissionDeniedError("cannot write into " + a.out));
    }
    std::fprintf(fp, "# R00,R01,R02,R10,R11,R12,R20,R21,R22,tx,ty,tz\n");
    for (int64_t i = 0; i < p.poses.rows(); ++i) {
      const Pose X = PoseFromRow(p.poses, i);
      const Mat3 R = X.linear();
      std::fprintf(fp, "%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.7f,%.6f,%.6f,%.6f\n", R(0, 0),
                   R(0, 1), R(0, 2), R(1, 0), R(1, 1), R(1, 2), R(2, 0), R(2, 1), R(2, 2),
                   X.translation().x(), X.translation().y(), X.translation().z());
      std::fprintf(fl, "%d\n", p.labels[i]);
    }
    std::fclose(fp);
    std::fclose(fl);
    written.push_back(poses_csv);
    written.push_back(labels_txt);
  }
  for (const auto& w : written) std::printf("wrote %s\n", w.c_str());
  return kExitOk;
}

}  // namespace

void RegisterGenerateCommand(CLI::App& app) {
  auto args = std::make_shared<GenerateArgs>();
  args->gen.threads = DefaultThreads();
  CLI::App* cmd = app.add_subcommand("generate", "generate a dataset of labelled scene/object pairs");
  cmd->add_option("--out", args->gen.out_dir, "output directory")->required();
  cmd->add_option("--pairs", args->gen.num_pairs, "number of pairs")->check(CLI::PositiveNumber);
  cmd->add_option("--seed", args->gen.seed, "dataset seed (pairs are deterministic in it)");
  cmd->add_option("--threads", args->gen.threads, "worker threads")->check(CLI::Range(1, 256));
  cmd->add_option("--pairs-per-shard", args->gen.pairs_per_shard, "pairs per shard file")
      ->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--zstd-level", args->gen.zstd_level, "zstd compression level")->check(CLI::Range(1, 19));
  AddWorldFlags(cmd, &args->world);
  cmd->callback([args]() { std::exit(RunGenerate(*args)); });
}

void RegisterInspectCommand(CLI::App& app) {
  auto path = std::make_shared<std::string>();
  auto json = std::make_shared<bool>(false);
  CLI::App* cmd = app.add_subcommand("inspect", "print statistics of a dataset");
  cmd->add_option("path", *path, "dataset directory or shard file")->required();
  cmd->add_flag("--json", *json, "print JSON");
  cmd->callback([path, json]() { std::exit(RunInspect(*path, *json)); });
}

void RegisterRenderCommand(CLI::App& app) {
  auto args = std::make_shared<RenderArgs>();
  CLI::App* cmd = app.add_subcommand(
      "render", "write PNGs of a pair: depth images, and the scene cloud with queries by label");
  cmd->add_option("--data", args->data, "dataset to read the pair from (else it is generated)");
  cmd->add_option("--pair", args->pair, "pair index")->check(CLI::NonNegativeNumber);
  cmd->add_option("--seed", args->seed, "generator seed when generating");
  cmd->add_option("--out", args->out, "output path prefix");
  AddWorldFlags(cmd, &args->world);
  cmd->callback([args]() { std::exit(RunRender(*args)); });
}

void RegisterBenchDataCommand(CLI::App& app) {
  auto args = std::make_shared<BenchArgs>();
  CLI::App* cmd = app.add_subcommand("bench-data", "measure pair generation speed");
  cmd->add_option("--pairs", args->pairs, "pairs to generate")->check(CLI::Range(1, 100000));
  cmd->add_option("--threads", args->threads, "threads (default: all cores)");
  cmd->add_option("--seed", args->seed, "seed");
  cmd->add_option("--json", args->json, "also write the result to this file");
  AddWorldFlags(cmd, &args->world);
  cmd->callback([args]() { std::exit(RunBenchData(*args)); });
}

void RegisterCheckLabelsCommand(CLI::App& app) {
  auto args = std::make_shared<CheckArgs>();
  CLI::App* cmd = app.add_subcommand(
      "check-labels",
      "check FCL labels against a dense point-sampled signed-distance test on fresh pairs");
  cmd->add_option("--pairs", args->pairs, "pairs to generate")->check(CLI::Range(1, 100000));
  cmd->add_option("--queries-per-pair", args->queries_per_pair, "random queries checked per pair")
      ->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--threads", args->threads, "threads (default: all cores)");
  cmd->add_option("--seed", args->seed, "seed");
  cmd->add_option("--margin", args->margin, "near-contact band skipped, metres");
  cmd->add_option("--spacing", args->spacing, "surface sample spacing, metres");
  cmd->add_option("--json", args->json, "also write the result to this file");
  AddWorldFlags(cmd, &args->world);
  cmd->callback([args]() { std::exit(RunCheckLabels(*args)); });
}

void RegisterQueriesToShardsCommand(CLI::App& app) {
  struct Args {
    std::string in, out;
    int pairs_per_shard = 256;
    std::vector<std::string> extra_copies;  // KIND=N
  };
  auto args = std::make_shared<Args>();
  CLI::App* cmd = app.add_subcommand(
      "queries-to-shards",
      "turn labelled planner questions (scn_bench_rearrange --record-queries) into dataset "
      "shards for scn train: each labelled object-pose question one pair in M, each scene's "
      "labelled configurations one pair per link");
  cmd->add_option("--in", args->in, "folder of recordings (questions.scnq + labels.scnq, any depth)")
      ->required();
  cmd->add_option("--out", args->out, "folder for queries-NNNNN.scnd and queries.json")->required();
  cmd->add_option("--pairs-per-shard", args->pairs_per_shard, "pairs per shard")
      ->check(CLI::Range(1, 1 << 20));
  cmd->add_option("--extra-copies", args->extra_copies,
                  "KIND=N (repeat): each pose question also adds N pairs of only its items of "
                  "that question kind (e.g. gripper_at_grasp=2), and each scene and link N pairs "
                  "of only its configurations of that kind (e.g. arm_at_grasp=3), so the kind "
                  "weighs more in training; N in [0, 16]");
  cmd->callback([args]() {
    std::array<int, planning::kNumQuestionKinds> extra{};
    for (const std::string& kv : args->extra_copies) {
      const auto key_value = SplitKeyValue(kv);
      int n = -1;
      const absl::StatusOr<planning::QuestionKind> kind =
          key_value ? planning::ParseQuestionKind(key_value->first)
                    : absl::InvalidArgumentError("no KIND before '='");
      if (!kind.ok() || !absl::SimpleAtoi(key_value->second, &n)) {
        std::fprintf(stderr, "queries-to-shards: --extra-copies '%s': expected KIND=N (%s)\n",
                     kv.c_str(),
                     kind.ok() ? "N is not an integer"
                               : std::string(kind.status().message()).c_str());
        std::exit(2);
      }
      extra[static_cast<size_t>(*kind)] = n;
    }
    const absl::StatusOr<benchmarks::QueryPairStats> st =
        benchmarks::ConvertRecordings(args->in, args->out, args->pairs_per_shard, extra);
    if (!st.ok()) {
      std::fprintf(stderr, "queries-to-shards: %s\n", st.status().ToString().c_str());
      std::exit(1);
    }
    std::printf("%lld pairs (%lld poses, %lld colliding) in %s: %lld from %lld configuration "
                "questions; %lld unlabelled pose and %lld unlabelled configuration questions\n",
                static_cast<long long>(st->pairs), static_cast<long long>(st->poses),
                static_cast<long long>(st->collisions), args->out.c_str(),
                static_cast<long long>(st->configuration_pairs),
                static_cast<long long>(st->converted_configuration_questions),
                static_cast<long long>(st->unlabelled),
                static_cast<long long>(st->unlabelled_configurations));
    std::exit(0);
  });
}

void RegisterDemoCommand(CLI::App& app) {
  auto args = std::make_shared<DemoArgs>();
  CLI::App* cmd = app.add_subcommand(
      "demo", "the main job on built-in defaults: generate a scene, render it, label queries");
  cmd->add_option("--seed", args->seed, "seed");
  cmd->add_option("--out", args->out, "output directory for pictures");
  cmd->add_option("--show", args->show, "queries to print");
  AddWorldFlags(cmd, &args->world);
  cmd->callback([args]() { std::exit(RunDemo(*args)); });
}

}  // namespace scn::tools
