// The paper's trajectory benchmark (Table I protocol): for every pair, each
// method encodes the scene and the query object and scores the pair's
// trajectory poses; all methods see the same queries in the same run and
// are scored against the pair's FCL labels.
//
// Inputs per method: the scene is the pair's rendered cloud, a sparse draw
// from it (below), or, for a method taking true meshes, the scene meshes
// plus the table; the object is
// the observed (single-view) cloud, a "fully observed" cloud sampled from
// the whole object mesh, or the true mesh. Poses are the pair's X_MQ (the
// object's centroid frame Q), converted to the checker layout once.
//
// Timing per pair and method: encode (scene + object) and score wall time;
// per-query time = (encode + score) / queries of the pair, summarised as
// mean and standard deviation over pairs, plus the score-only figure.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/engine/collision_checker.h"
#include "core/world/pair.h"

namespace scn::benchmarks {

enum class ObjectInput { kObservedCloud, kFullCloud, kTrueMesh };
// kSparseCloud: TrajectoryOptions::sparse_scene_points drawn with
// replacement from the pair's cloud (per pair: seed + pair index). The
// published reference benchmark fed its baselines 4,096 scene points while
// the network got 32,768; these rows reproduce that protocol.
enum class SceneInput { kCloud, kSparseCloud, kTrueMeshes };

// Encodes the pair's true meshes; set for methods taking kTrueMeshes or
// kTrueMesh (the ground-truth checker's extra entry points).
struct MeshEncoder {
  virtual ~MeshEncoder() = default;
  virtual absl::StatusOr<std::shared_ptr<const SceneEncoding>> EncodeScene(
      const PairSample& pair) const = 0;
  virtual absl::StatusOr<std::shared_ptr<const ObjectEncoding>> EncodeObject(
      const PairSample& pair) const = 0;
};

struct TrajectoryMethod {
  std::string name;                   // table row
  const CollisionChecker* checker = nullptr;
  SceneInput scene = SceneInput::kCloud;
  ObjectInput object = ObjectInput::kObservedCloud;
  const MeshEncoder* meshes = nullptr;  // for true-mesh inputs
  bool reference = false;               // the ground truth: also checked against the labels
};

struct TrajectoryOptions {
  int full_object_points = 1024;  // points of the fully observed object cloud
  int sparse_scene_points = 4096;  // points of the kSparseCloud scene
  uint64_t seed = 0;              // its sampling seed (per pair: seed + pair index)
  bool progress = true;
};

struct MethodResult {
  std::string name;
  std::string checker;  // capabilities().name
  int64_t queries = 0;  // scored (in volume for every method)
  double accuracy = 0, precision = 0, recall = 0, f1 = 0, average_precision = 0;
  double threshold = 0.5;
  bool probabilistic = true;  // graded scores: a curve; else one operating point
  // Microseconds per query over pairs: encode + score, and score only.
  double us_per_query_mean = 0, us_per_query_std = 0;
  double score_us_per_query_mean = 0, score_us_per_query_std = 0;
  double encode_ms_mean = 0;  // scene + object, per pair
  // Reference only: queries whose answer differs from the stored label.
  bool reference = false;
  int64_t label_disagreements = 0;
  // Every scored query's probability (same order for every method).
  std::vector<float> probabilities;
};

struct TrajectoryResult {
  int64_t pairs = 0;
  int64_t queries = 0;            // scored by every method
  int64_t excluded_queries = 0;   // out of volume for at least one method
  double positive_fraction = 0;   // label 1 among scored queries
  std::vector<uint8_t> labels;    // scored queries' labels
  std::vector<MethodResult> methods;
};

// Runs every method over up to `max_pairs` pairs of `source` (all when
// < 0). Errors: InvalidArgument for a method without a checker, or a true-
// mesh method without `meshes`; FailedPrecondition when a pair lacks the
// scene meshes a method needs; a checker's status otherwise.
absl::StatusOr<TrajectoryResult> RunTrajectoryBenchmark(PairSource& source, int64_t max_pairs,
                                                        const std::vector<TrajectoryMethod>& methods,
                                                        const TrajectoryOptions& options = {});

// Markdown table: method, accuracy, AP, precision, recall, time per query
// (mean +- std), score-only time, and speed relative to `baseline_row`
// (a method name; empty: none).
std::string TrajectoryMarkdown(const TrajectoryResult& result, const std::string& speed_reference);
// JSON document (no per-query probabilities).
std::string TrajectoryJson(const TrajectoryResult& result);
// Precision-recall curves of the probabilistic methods, and the operating
// point of the binary ones, into one PNG.
absl::Status WriteTrajectoryPrPlot(const TrajectoryResult& result, const std::string& path);

}  // namespace scn::benchmarks
