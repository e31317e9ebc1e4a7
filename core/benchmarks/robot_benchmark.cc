#include "core/benchmarks/robot_benchmark.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/baselines/common.h"
#include "core/common/parallel_for.h"
#include "core/common/progress.h"
#include "core/common/status.h"
#include "core/common/stopwatch.h"
#include "core/engine/robot_checker.h"
#include "core/geometry/mesh_properties.h"
#include "core/model/metrics.h"
#include "core/planning/grasp_sampler.h"
#include "core/planning/gripper.h"
#include "core/robot/kinematics.h"
#include "core/world/scene.h"

namespace scn::benchmarks {
namespace {

using Clock = SteadyClock;
using panda::kNumJoints;
using panda::kNumLearnedLinks;

// Link slots per configuration: the learned links, then the held object.
constexpr int kSlots = kNumLearnedLinks + 1;
constexpr int kHeldObjectDraws = 16;

absl::Status InScene(const absl::Status& status, int scene) {
  return absl::Status(status.code(),
                      absl::StrCat("robot benchmark, scene ", scene, ": ", status.message()));
}

absl::Status ValidateOptions(const RobotBenchmarkOptions& o,
                             const std::vector<RobotMethod>& methods) {
  if (o.scenes < 1) return absl::InvalidArgumentError("robot benchmark: scenes must be >= 1");
  if (o.ik_configs < 0 || o.random_configs < 0 || o.ik_configs + o.random_configs == 0)
    return absl::InvalidArgumentError(
        "robot benchmark: configuration counts must be >= 0 and not both 0");
  if (!(o.held_fraction >= 0 && o.held_fraction <= 1))
    return absl::InvalidArgumentError("robot benchmark: held_fraction must be in [0, 1]");
  if (o.points_per_link < 1 || o.held_object_points < 1)
    return absl::InvalidArgumentError("robot benchmark: point counts must be >= 1");
  if (o.threads < 0) return absl::InvalidArgumentError("robot benchmark: threads must be >= 0");
  if (methods.empty()) return absl::InvalidArgumentError("robot benchmark: no methods");
  for (const RobotMethod& m : methods)
    if (!m.checker)
      return absl::InvalidArgumentError(absl::StrCat("robot benchmark: ", m.name, ": no checker"));
  return absl::OkStatus();
}

// The object a scene's robot holds, and how.
struct HeldObject {
  std::shared_ptr<const ObjectModel> model;
  std::shared_ptr<const CollisionMesh> mesh;
  PointCloud cloud_O;
  Pose X_HO = Pose::Identity();
  double opening = panda::kMaxOpening;
};

absl::StatusOr<HeldObject> DrawHeldObject(const ObjectSource& objects,
                                          const planning::Gripper& gripper, int points,
                                          Rng& rng) {
  planning::AntipodalSamplerOptions so;
  so.num_grasps = 1;
  for (int draw = 0; draw < kHeldObjectDraws; ++draw) {
    SCN_ASSIGN_OR_RETURN(std::shared_ptr<const ObjectModel> model, objects.Sample(rng));
    SCN_ASSIGN_OR_RETURN(const std::vector<planning::Grasp> grasps,
                         planning::SampleAntipodalGrasps(model->mesh_O, gripper, so,
                                                         rng.NextU64()));
    if (grasps.empty()) continue;  // too wide or thin to hold: another object
    HeldObject h;
    h.model = model;
    h.mesh = CollisionMesh::Create(model->mesh_O);
    h.cloud_O = SampleSurfacePoints(model->mesh_O, points, rng.NextU64());
    h.X_HO = grasps[0].X_OH.inverse();
    h.opening = std::clamp(grasps[0].width, 0.0, panda::kMaxOpening);
    return h;
  }
  return absl::NotFoundError(
      absl::StrCat("no graspable held object in ", kHeldObjectDraws, " draws"));
}

enum Region : uint8_t { kInside = 0, kBelow, kAbove, kBeside };

// Where each slot's cloud centroid lies relative to `volume_M` (kSlots).
void SlotRegions(const RobotConfig& c, const Pose& X_MB, const std::vector<Vec3>& centroids_L,
                 const Pose& X_HO, const Vec3& held_centroid_O, const Aabb& volume_M,
                 uint8_t* regions) {
  Pose X_BF[panda::kNumFrames];
  panda::ForwardKinematics(c.q.data(), c.opening, X_BF);
  for (int l = 0; l < kSlots; ++l) {
    Vec3 p_M;
    if (l < kNumLearnedLinks) {
      p_M = X_MB * (X_BF[panda::LinkFrameIndex(panda::kLearnedLinks[l])] * centroids_L[l]);
    } else {
      p_M = X_MB * (X_BF[static_cast<int>(panda::Frame::kHand)] * (X_HO * held_centroid_O));
    }
    regions[l] = volume_M.Contains(p_M)          ? kInside
                 : p_M.z() < volume_M.min.z()    ? kBelow
                 : p_M.z() >= volume_M.max.z()   ? kAbove
                                                 : kBeside;
  }
}

// One method's scores of one scene, kSlots per configuration.
struct SceneScores {
  std::vector<float> config;
  std::vector<float> link;
  std::vector<uint8_t> link_oov;
};

struct MethodAccumulator {
  std::unique_ptr<RobotCollisionChecker> robot;
  double encode_ms_total = 0, check_s_total = 0;
  int64_t links_placed = 0;
};

// Scores one group (all holding or none) of `configs` with one Check call.
absl::Status ScoreGroup(const RobotCollisionChecker& robot, const SceneEncoding& scene,
                        const std::vector<RobotConfig>& configs, bool held,
                        const ObjectEncoding* held_encoding, const Pose& X_MB, const Pose& X_HO,
                        SceneScores* out, double* check_s, int64_t* links_placed) {
  std::vector<int64_t> index;
  std::vector<double> joints, openings;
  for (size_t i = 0; i < configs.size(); ++i) {
    if (configs[i].held != held) continue;
    index.push_back(static_cast<int64_t>(i));
    joints.insert(joints.end(), configs[i].q.data(), configs[i].q.data() + kNumJoints);
    openings.push_back(configs[i].opening);
  }
  if (index.empty()) return absl::OkStatus();
  RobotQuery query;
  query.joints = joints.data();
  query.num_configs = static_cast<int64_t>(index.size());
  query.openings = openings.data();
  query.num_openings = query.num_configs;
  query.X_MB = X_MB;
  if (held) {
    query.attached = held_encoding;
    query.X_HO = X_HO;
  }
  query.self_collision = false;  // configurations are sampled free of it
  query.return_links = true;
  RobotResult result;
  const Clock::time_point t0 = Clock::now();
  SCN_RETURN_IF_ERROR(robot.Check(scene, query, &result));
  *check_s += SecondsSince(t0);
  const int L = result.num_links;
  *links_placed += query.num_configs * L;
  for (size_t k = 0; k < index.size(); ++k) {
    const int64_t i = index[k];
    out->config[i] = result.probabilities[k];
    for (int l = 0; l < L; ++l) {
      out->link[i * kSlots + l] = result.link_probabilities[k * L + l];
      out->link_oov[i * kSlots + l] = result.link_out_of_volume[k * L + l];
    }
  }
  return absl::OkStatus();
}

}  // namespace

std::vector<std::string> RobotMethodNames() {
  return {"learned",      "mc-fcl",        "mc-fcl-tuned",
          "mc-sdf-scene", "mc-sdf-object", "mc-fcl-fill"};
}

absl::StatusOr<std::vector<RobotMethod>> MakeRobotMethods(
    const std::vector<std::string>& names, const CollisionChecker* learned,
    const BaselineSet& baselines, double learned_threshold) {
  const std::vector<std::string> all = RobotMethodNames();
  for (const std::string& n : names)
    if (std::find(all.begin(), all.end(), n) == all.end())
      return absl::InvalidArgumentError(absl::StrCat("unknown robot benchmark method '", n,
                                                     "'; known: ", absl::StrJoin(all, ", ")));
  // The trajectory benchmark's factory makes the checkers, so both
  // benchmarks always score the same checker under one name.
  SCN_ASSIGN_OR_RETURN(const std::vector<TrajectoryMethod> made,
                       MakeTrajectoryMethods(names, learned, baselines));
  std::vector<RobotMethod> methods;
  for (const TrajectoryMethod& t : made) {
    RobotMethod m;
    m.name = t.name;
    m.checker = t.checker;
    if (t.name == "learned") m.threshold = learned_threshold;
    methods.push_back(m);
  }
  return methods;
}

const char* RobotSubsetName(int subset) {
  static const char* const kNames[kNumRobotSubsets] = {"ik", "ik+held", "random", "random+held"};
  return subset >= 0 && subset < kNumRobotSubsets ? kNames[subset] : "?";
}

RobotMetrics ComputeRobotMetrics(const float* scores, const uint8_t* labels, int64_t n,
                                 double threshold) {
  const BinaryMetrics b = ComputeBinaryMetrics(scores, labels, n, threshold);
  RobotMetrics m;
  m.count = b.count;
  m.positives = b.positives;
  m.tp = b.tp;
  m.fp = b.fp;
  m.tn = b.tn;
  m.fn = b.fn;
  m.accuracy = b.accuracy;
  m.precision = b.precision;
  m.recall = b.recall;
  m.average_precision = b.average_precision;
  m.false_free_rate = b.positives > 0 ? static_cast<double>(b.fn) / b.positives : 0.0;
  return m;
}

absl::StatusOr<RobotBenchmarkResult> RunRobotBenchmark(const RobotBenchmarkOptions& options,
                                                       const std::vector<RobotMethod>& methods) {
  SCN_RETURN_IF_ERROR(ValidateOptions(options, methods));
  RobotBenchmarkResult result;
  result.options = options;
  panda::LinkCollisionModel links = panda::LinkCollisionModel::BuiltIn();
  result.link_model = "built-in";
  if (!options.robot_meshes_dir.empty()) {
    SCN_ASSIGN_OR_RETURN(links, panda::LinkCollisionModel::LoadMeshDirectory(
                                    options.robot_meshes_dir));
    result.link_model = options.robot_meshes_dir;
  }
  ConfigSamplerOptions so = options.sampler;
  so.points_per_link = options.points_per_link;
  so.link_cloud_seed = 0;  // RobotCollisionChecker::Create's default
  SCN_ASSIGN_OR_RETURN(const std::unique_ptr<RobotConfigSampler> sampler,
                       RobotConfigSampler::Create(links, so));
  const RobotGroundTruth truth(links);
  SCN_ASSIGN_OR_RETURN(const planning::Gripper gripper, planning::Gripper::Create(links));
  std::shared_ptr<const ObjectSource> objects = options.objects;
  if (!objects) {
    SCN_ASSIGN_OR_RETURN(objects, ObjectSource::Create({}));
  }

  std::vector<MethodAccumulator> acc(methods.size());
  for (size_t k = 0; k < methods.size(); ++k) {
    // Not owned: the caller keeps the checker alive for the call.
    std::shared_ptr<const CollisionChecker> alias(std::shared_ptr<const CollisionChecker>(),
                                                  methods[k].checker);
    SCN_ASSIGN_OR_RETURN(acc[k].robot,
                         RobotCollisionChecker::Create(alias, links, options.points_per_link));
    result.methods.emplace_back();
  }
  const int threads = ResolveThreads(options.threads);
  // kSlots per configuration.
  std::vector<uint8_t> link_labels_all, link_present_all, link_region_all;
  std::vector<std::vector<float>> config_p(methods.size()), link_p(methods.size());
  std::vector<uint8_t> link_oov_any;

  ProgressBar bar(options.scenes, "robot benchmark", options.progress);
  for (int s = 0; s < options.scenes; ++s) {
    Rng rng(Rng::Mix(options.seed, static_cast<uint64_t>(s)));
    absl::StatusOr<Scene> scene = GenerateScene(*objects, rng, options.render.scene);
    if (!scene.ok()) return InScene(scene.status(), s);
    const Camera camera = SampleCamera(rng, Vec3::Zero(), options.render.camera);
    absl::StatusOr<PointCloud> cloud_M = RenderSceneCloud(*scene, camera, options.render, rng);
    if (!cloud_M.ok()) return InScene(cloud_M.status(), s);
    absl::StatusOr<HeldObject> held =
        DrawHeldObject(*objects, gripper, options.held_object_points, rng);
    if (!held.ok()) return InScene(held.status(), s);

    std::vector<RobotConfig> configs;
    for (ConfigKind kind : {ConfigKind::kIk, ConfigKind::kRandom}) {
      const int n = kind == ConfigKind::kIk ? options.ik_configs : options.random_configs;
      absl::StatusOr<std::vector<RobotConfig>> drawn = sampler->Sample(kind, n, rng);
      if (!drawn.ok()) return InScene(drawn.status(), s);
      const int holding = static_cast<int>(std::lround(options.held_fraction * n));
      for (int i = 0; i < holding; ++i) {
        (*drawn)[i].held = true;
        (*drawn)[i].opening = held->opening;
      }
      configs.insert(configs.end(), drawn->begin(), drawn->end());
    }
    const int64_t n = static_cast<int64_t>(configs.size());

    // Ground truth, in parallel (CollisionScene is thread-safe).
    std::vector<uint8_t> labels(n * kSlots, 0);
    const Clock::time_point t_label = Clock::now();
    SCN_RETURN_IF_ERROR(ParallelFor(n, GrainFor(n, threads), threads, [&](int64_t b, int64_t e) {
      for (int64_t i = b; i < e; ++i)
        truth.Label(scene->collision, so.X_MB, configs[i],
                    configs[i].held ? held->mesh.get() : nullptr, held->X_HO,
                    labels.data() + i * kSlots);
      return absl::OkStatus();
    }));
    result.seconds_labelling += SecondsSince(t_label);

    std::vector<uint8_t> oov_any(n * kSlots, 0);
    for (size_t k = 0; k < methods.size(); ++k) {
      const CollisionChecker& checker = *methods[k].checker;
      const Clock::time_point t0 = Clock::now();
      auto scene_enc = checker.EncodeScene(cloud_M->data(), cloud_M->rows());
      if (!scene_enc.ok()) return InScene(scene_enc.status(), s);
      auto held_enc = checker.EncodeObject(held->cloud_O.data(), held->cloud_O.rows());
      if (!held_enc.ok()) return InScene(held_enc.status(), s);
      acc[k].encode_ms_total += 1e3 * SecondsSince(t0);
      SceneScores scores{std::vector<float>(n, 0.f), std::vector<float>(n * kSlots, 0.f),
                         std::vector<uint8_t>(n * kSlots, 1)};
      for (bool holding : {false, true}) {
        const absl::Status st =
            ScoreGroup(*acc[k].robot, **scene_enc, configs, holding, held_enc->get(), so.X_MB,
                       held->X_HO, &scores, &acc[k].check_s_total, &acc[k].links_placed);
        if (!st.ok()) return InScene(st, s);
      }
      config_p[k].insert(config_p[k].end(), scores.config.begin(), scores.config.end());
      for (int64_t i = 0; i < n * kSlots; ++i) oov_any[i] |= scores.link_oov[i];
      link_p[k].insert(link_p[k].end(), scores.link.begin(), scores.link.end());
    }
    const Vec3 held_centroid_O =
        held->cloud_O.cast<double>().colwise().mean().transpose();
    for (int64_t i = 0; i < n; ++i) {
      const RobotConfig& c = configs[i];
      const uint8_t* l = labels.data() + i * kSlots;
      uint8_t regions[kSlots];
      SlotRegions(c, so.X_MB, sampler->link_centroids_L(), held->X_HO, held_centroid_O,
                  so.reach_volume_M, regions);
      link_region_all.insert(link_region_all.end(), regions, regions + kSlots);
      bool colliding = false, seen = false;
      for (int j = 0; j < kSlots; ++j) {
        const bool present = j < kNumLearnedLinks || c.held;
        link_present_all.push_back(present ? 1 : 0);
        link_labels_all.push_back(l[j]);
        link_oov_any.push_back(oov_any[i * kSlots + j]);
        if (!present || !l[j]) continue;
        colliding = true;
        seen = seen || !oov_any[i * kSlots + j];
      }
      result.config_labels.push_back(colliding ? 1 : 0);
      result.config_subsets.push_back(
          static_cast<uint8_t>(2 * static_cast<int>(c.kind) + (c.held ? 1 : 0)));
      if (colliding && !seen) ++result.unseen_colliding_configs;
    }
    ++result.scenes;
    bar.Advance();
  }
  bar.Finish();

  // Links in every method's volume are scored; the rest are counted.
  std::vector<int64_t> scored;
  for (size_t i = 0; i < link_present_all.size(); ++i) {
    if (!link_present_all[i]) continue;
    if (link_oov_any[i]) {
      ++result.links_out_of_volume;
      result.colliding_links_out_of_volume += link_labels_all[i];
      if (link_labels_all[i]) {
        if (link_region_all[i] == kBelow) ++result.colliding_below_volume;
        else if (link_region_all[i] == kAbove) ++result.colliding_above_volume;
        else ++result.colliding_beside_volume;
      }
      continue;
    }
    scored.push_back(static_cast<int64_t>(i));
    result.link_labels.push_back(link_labels_all[i]);
  }
  result.links = static_cast<int64_t>(scored.size());
  for (uint8_t l : result.link_labels) result.colliding_links += l;
  result.configs = static_cast<int64_t>(result.config_labels.size());
  for (int64_t i = 0; i < result.configs; ++i) {
    result.colliding_configs += result.config_labels[i];
    ++result.subset_configs[result.config_subsets[i]];
    result.subset_colliding[result.config_subsets[i]] += result.config_labels[i];
  }

  for (size_t k = 0; k < methods.size(); ++k) {
    RobotMethodResult& r = result.methods[k];
    const CheckerCapabilities caps = methods[k].checker->capabilities();
    r.name = methods[k].name;
    r.checker = caps.name;
    r.threshold_is_default = std::isnan(methods[k].threshold);
    r.threshold = r.threshold_is_default ? caps.default_threshold : methods[k].threshold;
    r.probabilistic = caps.probabilistic;
    r.config_probabilities = std::move(config_p[k]);
    for (int64_t i : scored) r.link_probabilities.push_back(link_p[k][i]);
    r.configs = ComputeRobotMetrics(r.config_probabilities.data(), result.config_labels.data(),
                                    result.configs, r.threshold);
    r.links = ComputeRobotMetrics(r.link_probabilities.data(), result.link_labels.data(),
                                  result.links, r.threshold);
    for (int sub = 0; sub < kNumRobotSubsets; ++sub) {
      std::vector<float> p;
      std::vector<uint8_t> l;
      for (int64_t i = 0; i < result.configs; ++i) {
        if (result.config_subsets[i] != sub) continue;
        p.push_back(r.config_probabilities[i]);
        l.push_back(result.config_labels[i]);
      }
      r.subsets[sub] = ComputeRobotMetrics(p.data(), l.data(), static_cast<int64_t>(p.size()),
                                           r.threshold);
    }
    for (int step = 1; step < 20 && r.probabilistic; ++step) {
      r.sweep_thresholds.push_back(0.05 * step);
      r.sweep.push_back(ComputeRobotMetrics(r.config_probabilities.data(),
                                            result.config_labels.data(), result.configs,
                                            r.sweep_thresholds.back()));
    }
    r.encode_ms_per_scene = acc[k].encode_ms_total / result.scenes;
    r.us_per_config = result.configs ? 1e6 * acc[k].check_s_total / result.configs : 0;
    r.us_per_link = acc[k].links_placed ? 1e6 * acc[k].check_s_total / acc[k].links_placed : 0;
  }
  return result;
}

}  // namespace scn::benchmarks
