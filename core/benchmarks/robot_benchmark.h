// The robot benchmark: Franka Panda configurations whose links reach into a
// table-top scene, scored by every checker through RobotCollisionChecker
// (the path the service's robot queries take) against FCL on the true
// meshes. This is the question MPPI planning asks the model.
//
// Per scene (seed: Rng::Mix(seed, scene index)):
//  1. the pair generator's scene, camera and rendered scene cloud
//     (GenerateScene, SampleCamera, RenderSceneCloud with `render`);
//  2. a held object: drawn from the object source, with one antipodal grasp
//     (core/planning/grasp_sampler.h, the fully open gripper); held at
//     X_HO = X_OH^-1 with the fingers closed to the grasp width. Checkers see
//     its cloud as a planner knows a grasped object: `held_object_points`
//     points sampled over the whole mesh;
//  3. `ik_configs` and `random_configs` configurations (robot_configs.h);
//     the first round(held_fraction * n) of each kind hold the object;
//  4. ground truth: FCL of every learned link and the held object against
//     the table and the true object meshes (RobotGroundTruth);
//  5. every method: encode the scene cloud and the held object's cloud,
//     RobotCollisionChecker::Check the empty-hand and the holding
//     configurations, link probabilities returned.
//
// Metrics, positive = collision, a configuration collides when any link or
// the held object does:
//  - configuration level: RobotResult::probabilities (the largest link
//    probability over links in the checker's volume; links outside it count
//    as free, as the service answers) against the configuration label;
//  - link level: every link (and held object) whose centroid lies in every
//    method's volume, against its label. Colliding links outside the volume
//    are counted: no checker can see them.
// Accuracy, precision, recall and the rate of colliding configurations
// called free (fn / positives) at each method's threshold; AP threshold-free.
// Time: encode (scene + held object) per scene, and Check wall time per
// configuration and per link (Check time / (configurations x links)).
#pragma once

#include <cstdint>
#include <limits>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/benchmarks/methods.h"
#include "core/benchmarks/robot_configs.h"
#include "core/engine/collision_checker.h"
#include "core/world/pair_generator.h"
#include "core/world/shapes.h"

namespace scn::benchmarks {

// The spec's robot-link threshold of the reference policy (0.4), the
// learned rows' default here.
inline constexpr double kLearnedRobotLinkThreshold = 0.4;

struct RobotMethod {
  std::string name;
  const CollisionChecker* checker = nullptr;
  // Collision iff probability > threshold; NaN: the checker's default.
  double threshold = std::numeric_limits<double>::quiet_NaN();
};

// Methods the robot benchmark takes: the trajectory benchmark's rows that
// score a cloud scene with the object cloud given (link clouds are always
// fully sampled, so the "-full" and "-sparse" variants and the ground truth
// do not apply): learned, mc-fcl, mc-fcl-tuned, mc-sdf-scene, mc-sdf-object,
// mc-fcl-fill.
std::vector<std::string> RobotMethodNames();

// The methods named (RobotMethodNames() order), their checkers made by
// MakeTrajectoryMethods. The learned row gets `learned_threshold` (NaN: the
// model's default); `learned` may be null when it is not asked for.
// InvalidArgument for an unknown name or "learned" without its checker.
absl::StatusOr<std::vector<RobotMethod>> MakeRobotMethods(
    const std::vector<std::string>& names, const CollisionChecker* learned,
    const BaselineSet& baselines, double learned_threshold = kLearnedRobotLinkThreshold);

struct RobotBenchmarkOptions {
  int scenes = 4;
  int ik_configs = 64;      // per scene
  int random_configs = 64;  // per scene
  double held_fraction = 0.5;
  uint64_t seed = 0;
  ConfigSamplerOptions sampler;  // base pose X_MB, volumes, noise
  // Table, object counts, camera range, scene points and depth noise, as
  // the pair generator uses them.
  PairOptions render;
  std::shared_ptr<const ObjectSource> objects;  // null: the procedural library
  std::string robot_meshes_dir;                 // empty: the built-in link model
  int points_per_link = 1024;                   // RobotCollisionChecker::Create
  int held_object_points = 1024;
  int threads = 0;  // ground-truth labelling; 0 = every core
  bool progress = true;
};

struct RobotMetrics {
  int64_t count = 0, positives = 0;
  int64_t tp = 0, fp = 0, tn = 0, fn = 0;
  double accuracy = 0, precision = 0, recall = 0, average_precision = 0;
  double false_free_rate = 0;  // fn / positives (0 without positives)
};

// Metrics of n scores against labels at `threshold` (collision iff score >
// threshold); AP as ComputeBinaryMetrics (NaN without positives).
RobotMetrics ComputeRobotMetrics(const float* scores, const uint8_t* labels, int64_t n,
                                 double threshold);

// Configuration subsets reported separately, in this order.
inline constexpr int kNumRobotSubsets = 4;
const char* RobotSubsetName(int subset);  // "ik", "ik+held", "random", "random+held"

struct RobotMethodResult {
  std::string name;
  std::string checker;  // capabilities().name
  double threshold = 0.5;
  bool threshold_is_default = true;  // the checker's own default
  bool probabilistic = true;
  RobotMetrics configs;
  RobotMetrics links;
  RobotMetrics subsets[kNumRobotSubsets];  // configuration level
  // Configuration level at thresholds 0.05, 0.10, ..., 0.95 (probabilistic
  // checkers only; empty otherwise).
  std::vector<double> sweep_thresholds;
  std::vector<RobotMetrics> sweep;
  double encode_ms_per_scene = 0;          // scene + held object, mean over scenes
  double us_per_config = 0;                // Check wall time / configurations
  double us_per_link = 0;                  // Check wall time / (configurations x links)
  // Same order as RobotBenchmarkResult's labels.
  std::vector<float> config_probabilities;
  std::vector<float> link_probabilities;
};

struct RobotBenchmarkResult {
  RobotBenchmarkOptions options;
  std::string link_model;  // "built-in" or the mesh directory
  int scenes = 0;
  int64_t configs = 0, colliding_configs = 0;
  int64_t subset_configs[kNumRobotSubsets] = {};
  int64_t subset_colliding[kNumRobotSubsets] = {};
  int64_t links = 0, colliding_links = 0;  // scored: in every method's volume
  int64_t links_out_of_volume = 0, colliding_links_out_of_volume = 0;
  // Those colliding links by where their centroid lies: below the volume
  // (z < min), above it (z >= max), or beside it (x or y outside).
  int64_t colliding_below_volume = 0, colliding_above_volume = 0, colliding_beside_volume = 0;
  // Colliding configurations none of whose colliding links is in volume: a
  // checker calls them colliding only through a false alarm on another link.
  int64_t unseen_colliding_configs = 0;
  double seconds_labelling = 0;
  std::vector<uint8_t> config_labels;
  std::vector<uint8_t> config_subsets;  // RobotSubsetName index per configuration
  std::vector<uint8_t> link_labels;
  std::vector<RobotMethodResult> methods;
};

// Runs the benchmark. Deterministic in the options apart from timings.
// InvalidArgument for bad options (scenes < 1, negative counts or none at
// all, held_fraction outside [0, 1], points < 1, threads < 0) or a method
// without a checker; the sampler's, the world's or a checker's status
// otherwise (naming the scene).
absl::StatusOr<RobotBenchmarkResult> RunRobotBenchmark(const RobotBenchmarkOptions& options,
                                                       const std::vector<RobotMethod>& methods);

// Markdown: a line of totals, the configuration-level table (threshold,
// accuracy, precision, recall, AP, colliding called free, times), the
// link-level table, the per-subset table and the threshold sweep.
std::string RobotBenchmarkMarkdown(const RobotBenchmarkResult& result);
// JSON (options summary, totals, per method; no per-query scores).
std::string RobotBenchmarkJson(const RobotBenchmarkResult& result);
// Precision-recall curves, configuration level (left) and link level
// (right), into one PNG.
absl::Status WriteRobotBenchmarkPlot(const RobotBenchmarkResult& result, const std::string& path);

}  // namespace scn::benchmarks
