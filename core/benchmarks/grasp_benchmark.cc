#include "core/benchmarks/grasp_benchmark.h"

#include <spdlog/spdlog.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <fstream>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>

#include "absl/strings/str_format.h"
#include "core/common/parallel_for.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/planning/gripper.h"
#include "core/robot/link_geometry.h"
#include "core/world/camera.h"
#include "core/world/scene.h"

namespace scn::benchmarks {

using planning::AboveTable;
using planning::AntipodalSamplerOptions;
using planning::Grasp;
using planning::Gripper;
using planning::PreGraspPose;
using planning::SampleAntipodalGrasps;
using planning::SampleGripperCloud;

namespace {

using Clock = std::chrono::steady_clock;

constexpr double kCosTolerance = 1e-12;

double SecondsSince(Clock::time_point start) {
  return std::chrono::duration<double>(Clock::now() - start).count();
}

double Ratio(int64_t num, int64_t den) {
  return den > 0 ? static_cast<double>(num) / static_cast<double>(den)
                 : std::numeric_limits<double>::quiet_NaN();
}

// fn(i) for i in [0, n) on core/common's shared pool, one index a chunk
// (items are scenes' objects or poses of very uneven cost); results are
// written by index.
template <typename Fn>
void ForEachIndex(int64_t n, int threads, const Fn& fn) {
  scn::ParallelFor(n, 1, threads, [&](int64_t begin, int64_t end) {
    for (int64_t i = begin; i < end; ++i) fn(i);
  });
}

absl::Status ValidateOptions(
    const GraspBenchmarkOptions& o,
    const std::vector<std::pair<std::string, const CollisionChecker*>>& checkers) {
  auto bad = [](const std::string& what) {
    return absl::InvalidArgumentError("RunGraspBenchmark: " + what);
  };
  if (o.scenes < 1) return bad(absl::StrFormat("scenes must be >= 1, got %d", o.scenes));
  if (o.categories.empty()) return bad("no categories");
  for (ShapeCategory c : o.categories) {
    if (static_cast<int>(c) >= kNumProceduralCategories) {
      return bad(absl::StrFormat("category '%s' is not procedural", CategoryName(c)));
    }
  }
  if (o.min_objects < 1 || o.max_objects < o.min_objects) {
    return bad(absl::StrFormat("need 1 <= min_objects <= max_objects, got %d and %d", o.min_objects,
                               o.max_objects));
  }
  if (o.grasps_per_object < 1) {
    return bad(absl::StrFormat("grasps_per_object must be >= 1, got %d", o.grasps_per_object));
  }
  if (!(std::isfinite(o.pregrasp_offset) && o.pregrasp_offset >= 0.0)) {
    return bad(
        absl::StrFormat("pregrasp_offset must be finite and >= 0, got %g", o.pregrasp_offset));
  }
  if (std::isnan(o.min_contact_height)) return bad("min_contact_height is NaN");
  if (!(o.max_approach_angle_deg >= 0.0 && o.max_approach_angle_deg <= 180.0)) {
    return bad(absl::StrFormat("max_approach_angle_deg must lie in [0, 180], got %g",
                               o.max_approach_angle_deg));
  }
  if (o.threads < 0) return bad(absl::StrFormat("threads must be >= 0, got %d", o.threads));
  if (o.gripper_points < 1) {
    return bad(absl::StrFormat("gripper_points must be >= 1, got %d", o.gripper_points));
  }
  for (size_t k = 0; k < checkers.size(); ++k) {
    if (checkers[k].second == nullptr) return bad(absl::StrFormat("checker %d is null", k));
    if (checkers[k].first.empty()) return bad(absl::StrFormat("checker %d has no name", k));
  }
  return absl::OkStatus();
}

absl::Status WithContext(const absl::Status& status, const std::string& context) {
  return absl::Status(status.code(), context + ": " + std::string(status.message()));
}

bool HasVolume(const Aabb& box) { return (box.extent().array() > 0.0).all(); }

void MeanStd(const std::vector<double>& values, double* mean, double* stddev) {
  *mean = 0;
  *stddev = 0;
  if (values.empty()) return;
  for (double v : values) *mean += v;
  *mean /= static_cast<double>(values.size());
  for (double v : values) *stddev += (v - *mean) * (v - *mean);
  *stddev = std::sqrt(*stddev / static_cast<double>(values.size()));
}

// Adds a scene's grasp and collision counts to a total (the whole run's
// GraspBenchmarkResult or its category's GraspCategorySummary: same fields).
template <typename Totals>
void AddSceneCounts(const GraspSceneSummary& s, Totals* t) {
  t->objects += s.objects;
  t->grasps += s.grasps;
  t->dropped_approach += s.dropped_approach;
  t->dropped_contact += s.dropped_contact;
  t->grasp_collisions += s.grasp_collisions;
  t->pregrasp_collisions += s.pregrasp_collisions;
  t->grasp_table_collisions += s.grasp_table_collisions;
  t->pregrasp_table_collisions += s.pregrasp_table_collisions;
}

// One checker's answers for the poses of one scene.
struct CheckerScores {
  std::vector<float> probabilities;
  std::vector<uint8_t> out_of_volume;
  double seconds = 0;
};

// `on_table` (empty, or one flag per pose): poses the exact table test
// found below the table top, scored 1 whatever the checker says.
absl::StatusOr<CheckerScores> ScoreScene(const CollisionChecker& checker, const PointCloud& scene_M,
                                         const PointCloud& gripper_H,
                                         const std::vector<float>& poses,
                                         const std::vector<uint8_t>& on_table) {
  CheckerScores out;
  const int64_t n = static_cast<int64_t>(poses.size() / 12);
  out.probabilities.assign(n, 0.0f);
  out.out_of_volume.assign(n, 0);
  const auto start = Clock::now();
  SCN_ASSIGN_OR_RETURN(auto scene, checker.EncodeScene(scene_M.data(), scene_M.rows()));
  SCN_ASSIGN_OR_RETURN(auto object, checker.EncodeObject(gripper_H.data(), gripper_H.rows()));
  SCN_RETURN_IF_ERROR(checker.ScorePoses(*scene, *object, poses.data(), n, out.probabilities.data(),
                                         out.out_of_volume.data()));
  for (size_t i = 0; i < on_table.size(); ++i)
    if (on_table[i]) out.probabilities[i] = 1.0f;
  out.seconds = SecondsSince(start);
  return out;
}

}  // namespace

void Confusion::Add(bool predicted, bool actual) {
  if (predicted) {
    ++(actual ? tp : fp);
  } else {
    ++(actual ? fn : tn);
  }
}

Confusion& Confusion::operator+=(const Confusion& other) {
  tp += other.tp;
  fp += other.fp;
  tn += other.tn;
  fn += other.fn;
  return *this;
}

double Confusion::accuracy() const { return Ratio(tp + tn, total()); }
double Confusion::precision() const { return Ratio(tp, tp + fp); }
double Confusion::recall() const { return Ratio(tp, tp + fn); }

Confusion CheckerGraspMetrics::all() const {
  Confusion c = grasp;
  c += pregrasp;
  return c;
}

absl::StatusOr<GraspBenchmarkResult> RunGraspBenchmark(
    const GraspBenchmarkOptions& options,
    const std::vector<std::pair<std::string, const CollisionChecker*>>& checkers) {
  SCN_RETURN_IF_ERROR(ValidateOptions(options, checkers));
  GraspBenchmarkResult result;
  result.options = options;
  const int threads = ResolveThreads(options.threads);
  result.labelling_threads = threads;

  // The gripper: one mesh for labels, one cloud for every checker.
  panda::LinkCollisionModel link_model = panda::LinkCollisionModel::BuiltIn();
  if (!options.robot_meshes_dir.empty()) {
    SCN_ASSIGN_OR_RETURN(link_model,
                         panda::LinkCollisionModel::LoadMeshDirectory(options.robot_meshes_dir));
  }
  SCN_ASSIGN_OR_RETURN(const Gripper gripper, Gripper::Create(link_model, options.gripper_opening));
  const PointCloud gripper_H =
      SampleGripperCloud(gripper, options.gripper_points, Rng::Mix(options.seed, 0x67726970));
  const Vec3 centroid_H = gripper_H.cast<double>().colwise().mean().transpose();
  result.gripper_centroid_H = centroid_H;

  std::vector<std::shared_ptr<ObjectSource>> sources;
  for (ShapeCategory c : options.categories) {
    ObjectSourceOptions so;
    so.categories = {c};
    SCN_ASSIGN_OR_RETURN(auto source, ObjectSource::Create(so));
    sources.push_back(std::move(source));
  }

  for (ShapeCategory c : options.categories) {
    const bool seen = std::any_of(result.categories.begin(), result.categories.end(),
                                  [c](const GraspCategorySummary& t) { return t.category == c; });
    if (!seen) result.categories.push_back({c});
  }

  std::vector<CheckerCapabilities> caps;
  for (const auto& [name, checker] : checkers) {
    caps.push_back(checker->capabilities());
    CheckerGraspMetrics m;
    m.name = name;
    m.threshold = caps.back().default_threshold;
    result.checkers.push_back(std::move(m));
  }

  PairOptions render = options.render;
  render.scene.min_objects = options.min_objects;
  render.scene.max_objects = options.max_objects;
  AntipodalSamplerOptions sampler = options.sampler;
  sampler.num_grasps = options.grasps_per_object;

  // The angle test in cosines; at 180 degrees every grasp passes, at 90 the
  // horizontal does (cos rounds to 6e-17 there).
  const double min_cos_down =
      options.max_approach_angle_deg >= 180.0
          ? -2.0
          : std::cos(options.max_approach_angle_deg * M_PI / 180.0) - kCosTolerance;

  for (int s = 0; s < options.scenes; ++s) {
    GraspSceneSummary summary;
    summary.index = s;
    summary.seed = Rng::Mix(options.seed, static_cast<uint64_t>(s));
    summary.category = options.categories[s % options.categories.size()];
    const std::string where =
        absl::StrFormat("RunGraspBenchmark: scene %d (%s)", s, CategoryName(summary.category));
    Rng rng(summary.seed);
    absl::StatusOr<Scene> scene_or = GenerateScene(*sources[s % sources.size()], rng, render.scene);
    if (!scene_or.ok()) return WithContext(scene_or.status(), where);
    const Scene& scene = *scene_or;
    summary.objects = static_cast<int>(scene.objects.size());
    const Camera camera = SampleCamera(rng, Vec3::Zero(), render.camera);
    absl::StatusOr<PointCloud> cloud_or = RenderSceneCloud(scene, camera, render, rng);
    if (!cloud_or.ok()) return WithContext(cloud_or.status(), where);
    const PointCloud& scene_M = *cloud_or;
    summary.scene_points = scene_M.rows();

    // Grasps on each object's true mesh, moved into M.
    auto start = Clock::now();
    std::vector<absl::StatusOr<std::vector<Grasp>>> per_object(scene.objects.size());
    ForEachIndex(static_cast<int64_t>(scene.objects.size()), threads, [&](int64_t j) {
      per_object[j] = SampleAntipodalGrasps(scene.objects[j].model->mesh_O, gripper, sampler,
                                            Rng::Mix(summary.seed, static_cast<uint64_t>(j) + 1));
    });
    std::vector<Pose> X_MH;  // grasp i at 2 i, its pre-grasp at 2 i + 1
    for (size_t j = 0; j < per_object.size(); ++j) {
      if (!per_object[j].ok()) return WithContext(per_object[j].status(), where);
      for (const Grasp& g : *per_object[j]) {
        const Pose X_MHg = scene.objects[j].X_WO * g.X_OH;
        // cos of the angle between the approach (hand z) and world -z.
        if (-X_MHg.linear()(2, 2) < min_cos_down) {
          ++summary.dropped_approach;
          continue;
        }
        const Pose& X_MO = scene.objects[j].X_WO;
        if (std::min((X_MO * g.contact1_O).z(), (X_MO * g.contact2_O).z()) <
            options.min_contact_height) {
          ++summary.dropped_contact;
          continue;
        }
        X_MH.push_back(X_MHg);
        X_MH.push_back(PreGraspPose(X_MHg, options.pregrasp_offset));
      }
    }
    summary.seconds_sampling = SecondsSince(start);
    const int64_t num_poses = static_cast<int64_t>(X_MH.size());
    summary.grasps = num_poses / 2;

    // FCL labels: the gripper against table and every object (the table
    // first, as CollisionScene::Collides does, and remembered).
    start = Clock::now();
    std::vector<uint8_t> labels(num_poses, 0), table(num_poses, 0);
    ForEachIndex(num_poses, threads, [&](int64_t i) {
      table[i] = scene.collision.CollidesWithTable(*gripper.collision(), X_MH[i]) ? 1 : 0;
      labels[i] =
          table[i] || scene.collision.CollidesWithObjects(*gripper.collision(), X_MH[i]) ? 1 : 0;
    });
    summary.seconds_labelling = SecondsSince(start);
    for (int64_t i = 0; i < num_poses; ++i) {
      (i % 2 == 0 ? summary.grasp_collisions : summary.pregrasp_collisions) += labels[i];
      (i % 2 == 0 ? summary.grasp_table_collisions : summary.pregrasp_table_collisions) += table[i];
    }

    // Scores, one checker at a time on this thread (nothing else running).
    std::vector<float> poses(num_poses * 12);
    for (int64_t i = 0; i < num_poses; ++i) PoseToRow12(X_MH[i], &poses[i * 12]);
    // table_as_plane: every checker sees the scene less its table points,
    // and the table is tested exactly, as grasp selection does.
    const PointCloud scored_scene_M = options.table_as_plane
                                          ? PointsAboveTable(scene_M, options.table_point_height)
                                          : PointCloud();
    std::vector<uint8_t> on_table;
    if (options.table_as_plane) {
      on_table.resize(num_poses);
      for (int64_t i = 0; i < num_poses; ++i)
        on_table[i] = AboveTable(gripper_H, X_MH[i], /*z_min=*/0.0) ? 0 : 1;
    }
    std::vector<CheckerScores> scores;
    if (num_poses > 0) {
      for (size_t k = 0; k < checkers.size(); ++k) {
        absl::StatusOr<CheckerScores> sc =
            ScoreScene(*checkers[k].second, options.table_as_plane ? scored_scene_M : scene_M,
                       gripper_H, poses, on_table);
        if (!sc.ok()) {
          return WithContext(sc.status(), where + ", checker '" + checkers[k].first + "'");
        }
        scores.push_back(*std::move(sc));
      }
    }

    // A pose counts for every checker or for none.
    std::vector<uint8_t> excluded(num_poses, 0);
    for (int64_t i = 0; i < num_poses; ++i) {
      const Vec3 c_M = X_MH[i] * centroid_H;
      for (size_t k = 0; k < checkers.size(); ++k) {
        if (scores[k].out_of_volume[i] ||
            (HasVolume(caps[k].volume_M) && !caps[k].volume_M.Contains(c_M))) {
          excluded[i] = 1;
        }
      }
    }
    for (int64_t i = 0; i < num_poses; ++i) {
      const bool is_grasp = i % 2 == 0;
      if (excluded[i]) {
        ++summary.excluded_poses;
        ++(is_grasp ? result.excluded_grasps : result.excluded_pregrasps);
        continue;
      }
      ++(is_grasp ? result.included_grasps : result.included_pregrasps);
      (is_grasp ? result.included_grasp_collisions : result.included_pregrasp_collisions) +=
          labels[i];
    }
    for (size_t k = 0; k < checkers.size(); ++k) {
      CheckerGraspMetrics& m = result.checkers[k];
      for (int64_t i = 0; i < num_poses; ++i) {
        m.flagged_out_of_volume += scores[k].out_of_volume[i];
        if (excluded[i]) continue;
        const bool predicted = scores[k].probabilities[i] > m.threshold;
        (i % 2 == 0 ? m.grasp : m.pregrasp).Add(predicted, labels[i] != 0);
      }
      if (summary.grasps > 0) {
        m.scene_seconds_per_grasp.push_back(scores[k].seconds / summary.grasps);
      }
    }

    AddSceneCounts(summary, &result);
    result.seconds_sampling += summary.seconds_sampling;
    result.seconds_labelling += summary.seconds_labelling;
    for (GraspCategorySummary& t : result.categories) {
      if (t.category != summary.category) continue;
      ++t.scenes;
      AddSceneCounts(summary, &t);
    }
    spdlog::info(
        "grasp benchmark scene {} ({}): {} objects, {} grasps, {} / {} collide at the grasp / "
        "pre-grasp, {} poses out of volume, sampling {:.3f} s, labels {:.3f} s",
        s, CategoryName(summary.category), summary.objects, summary.grasps,
        summary.grasp_collisions, summary.pregrasp_collisions, summary.excluded_poses,
        summary.seconds_sampling, summary.seconds_labelling);
    result.scenes.push_back(summary);
  }
  for (CheckerGraspMetrics& m : result.checkers) {
    MeanStd(m.scene_seconds_per_grasp, &m.seconds_per_grasp_mean, &m.seconds_per_grasp_std);
  }
  return result;
}

namespace {

std::string Percent(double v) {
  return std::isnan(v) ? std::string("n/a") : absl::StrFormat("%.1f", 100.0 * v);
}

nlohmann::json Number(double v) {
  return std::isfinite(v) ? nlohmann::json(v) : nlohmann::json(nullptr);
}

nlohmann::json ConfusionJson(const Confusion& c) {
  return {{"tp", c.tp},
          {"fp", c.fp},
          {"tn", c.tn},
          {"fn", c.fn},
          {"accuracy", Number(c.accuracy())},
          {"precision", Number(c.precision())},
          {"recall", Number(c.recall())}};
}

}  // namespace

std::string GraspBenchmarkMarkdown(const GraspBenchmarkResult& r) {
  std::string out = absl::StrFormat(
      "%d scenes, %d objects, %d grasps (%d more dropped by approach angle, %d by a contact on "
      "the table); FCL collisions %s%% at the grasp, %s%% at the pre-grasp (%.3g m); excluded "
      "(out of volume) %d grasp and %d pre-grasp poses\n\n",
      r.scenes.size(), r.objects, r.grasps, r.dropped_approach, r.dropped_contact,
      Percent(Ratio(r.grasp_collisions, r.grasps)), Percent(Ratio(r.pregrasp_collisions, r.grasps)),
      r.options.pregrasp_offset, r.excluded_grasps, r.excluded_pregrasps);
  out +=
      "| method | threshold | accuracy % | precision % | recall % | grasp acc / prec / rec % | "
      "pre-grasp acc / prec / rec % | ms per grasp |\n"
      "|---|---|---|---|---|---|---|---|\n";
  for (const CheckerGraspMetrics& m : r.checkers) {
    const Confusion all = m.all();
    out += absl::StrFormat(
        "| %s | %.3g | %s | %s | %s | %s / %s / %s | %s / %s / %s | %.3f +- %.3f |\n", m.name,
        m.threshold, Percent(all.accuracy()), Percent(all.precision()), Percent(all.recall()),
        Percent(m.grasp.accuracy()), Percent(m.grasp.precision()), Percent(m.grasp.recall()),
        Percent(m.pregrasp.accuracy()), Percent(m.pregrasp.precision()),
        Percent(m.pregrasp.recall()), 1e3 * m.seconds_per_grasp_mean,
        1e3 * m.seconds_per_grasp_std);
  }
  out +=
      "\n| category | scenes | objects | grasps | dropped by approach / contact | FCL "
      "collisions at the grasp % (with the table %) | at the pre-grasp % (with the table %) "
      "|\n|---|---|---|---|---|---|---|\n";
  for (const GraspCategorySummary& t : r.categories) {
    out +=
        absl::StrFormat("| %s | %d | %d | %d | %d / %d | %s (%s) | %s (%s) |\n",
                        CategoryName(t.category), t.scenes, t.objects, t.grasps, t.dropped_approach,
                        t.dropped_contact, Percent(Ratio(t.grasp_collisions, t.grasps)),
                        Percent(Ratio(t.grasp_table_collisions, t.grasps)),
                        Percent(Ratio(t.pregrasp_collisions, t.grasps)),
                        Percent(Ratio(t.pregrasp_table_collisions, t.grasps)));
  }
  return out;
}

std::string GraspBenchmarkJson(const GraspBenchmarkResult& r) {
  const GraspBenchmarkOptions& o = r.options;
  nlohmann::json j;
  std::vector<std::string> categories;
  for (ShapeCategory c : o.categories) categories.push_back(CategoryName(c));
  j["options"] = {{"scenes", o.scenes},
                  {"seed", o.seed},
                  {"categories", categories},
                  {"min_objects", o.min_objects},
                  {"max_objects", o.max_objects},
                  {"grasps_per_object", o.grasps_per_object},
                  {"pregrasp_offset", o.pregrasp_offset},
                  {"max_approach_angle_deg", o.max_approach_angle_deg},
                  {"min_contact_height", o.min_contact_height},
                  {"threads", o.threads},
                  {"gripper_opening", o.gripper_opening},
                  {"gripper_points", o.gripper_points},
                  {"robot_meshes_dir", o.robot_meshes_dir},
                  {"friction_cone_deg", o.sampler.friction_cone_deg},
                  {"approach_angles", o.sampler.approach_angles},
                  {"approaches_per_contact", o.sampler.approaches_per_contact},
                  {"standoff_step", o.sampler.standoff_step},
                  {"max_standoff", o.sampler.max_standoff},
                  {"scene_points", o.render.scene_points},
                  {"depth_noise", o.render.depth_noise}};
  j["totals"] = {{"scenes", r.scenes.size()},
                 {"objects", r.objects},
                 {"grasps", r.grasps},
                 {"dropped_approach", r.dropped_approach},
                 {"dropped_contact", r.dropped_contact},
                 {"grasp_collisions", r.grasp_collisions},
                 {"pregrasp_collisions", r.pregrasp_collisions},
                 {"grasp_table_collisions", r.grasp_table_collisions},
                 {"pregrasp_table_collisions", r.pregrasp_table_collisions},
                 {"excluded_grasps", r.excluded_grasps},
                 {"excluded_pregrasps", r.excluded_pregrasps},
                 {"included_grasps", r.included_grasps},
                 {"included_pregrasps", r.included_pregrasps},
                 {"included_grasp_collisions", r.included_grasp_collisions},
                 {"included_pregrasp_collisions", r.included_pregrasp_collisions},
                 {"seconds_sampling", r.seconds_sampling},
                 {"seconds_labelling", r.seconds_labelling},
                 {"labelling_threads", r.labelling_threads},
                 {"gripper_centroid_H",
                  {r.gripper_centroid_H.x(), r.gripper_centroid_H.y(), r.gripper_centroid_H.z()}}};
  j["categories"] = nlohmann::json::array();
  for (const GraspCategorySummary& t : r.categories) {
    j["categories"].push_back(
        {{"category", CategoryName(t.category)},
         {"scenes", t.scenes},
         {"objects", t.objects},
         {"grasps", t.grasps},
         {"dropped_approach", t.dropped_approach},
         {"grasp_collisions", t.grasp_collisions},
         {"pregrasp_collisions", t.pregrasp_collisions},
         {"grasp_table_collisions", t.grasp_table_collisions},
         {"pregrasp_table_collisions", t.pregrasp_table_collisions},
         {"grasp_collision_fraction", Number(Ratio(t.grasp_collisions, t.grasps))},
         {"pregrasp_collision_fraction", Number(Ratio(t.pregrasp_collisions, t.grasps))}});
  }
  j["scenes"] = nlohmann::json::array();
  for (const GraspSceneSummary& s : r.scenes) {
    j["scenes"].push_back({{"index", s.index},
                           {"seed", s.seed},
                           {"category", CategoryName(s.category)},
                           {"objects", s.objects},
                           {"grasps", s.grasps},
                           {"dropped_approach", s.dropped_approach},
                           {"dropped_contact", s.dropped_contact},
                           {"grasp_collisions", s.grasp_collisions},
                           {"pregrasp_collisions", s.pregrasp_collisions},
                           {"grasp_table_collisions", s.grasp_table_collisions},
                           {"pregrasp_table_collisions", s.pregrasp_table_collisions},
                           {"excluded_poses", s.excluded_poses},
                           {"scene_points", s.scene_points},
                           {"seconds_sampling", s.seconds_sampling},
                           {"seconds_labelling", s.seconds_labelling}});
  }
  j["checkers"] = nlohmann::json::array();
  for (const CheckerGraspMetrics& m : r.checkers) {
    j["checkers"].push_back({{"name", m.name},
                             {"threshold", m.threshold},
                             {"all", ConfusionJson(m.all())},
                             {"grasp", ConfusionJson(m.grasp)},
                             {"pregrasp", ConfusionJson(m.pregrasp)},
                             {"flagged_out_of_volume", m.flagged_out_of_volume},
                             {"seconds_per_grasp_mean", m.seconds_per_grasp_mean},
                             {"seconds_per_grasp_std", m.seconds_per_grasp_std},
                             {"scene_seconds_per_grasp", m.scene_seconds_per_grasp}});
  }
  return j.dump(2) + "\n";
}

absl::Status WriteGraspBenchmarkFiles(const GraspBenchmarkResult& result,
                                      const std::string& json_path,
                                      const std::string& markdown_path) {
  auto write = [](const std::string& path, const std::string& text) -> absl::Status {
    std::ofstream f(path);
    if (f) f << text;
    if (!f) {
      return absl::PermissionDeniedError("WriteGraspBenchmarkFiles: cannot write " + path);
    }
    return absl::OkStatus();
  };
  if (!json_path.empty()) SCN_RETURN_IF_ERROR(write(json_path, GraspBenchmarkJson(result)));
  if (!markdown_path.empty()) {
    SCN_RETURN_IF_ERROR(write(markdown_path, GraspBenchmarkMarkdown(result)));
  }
  return absl::OkStatus();
}

}  // namespace scn::benchmarks
