// The planner's labelled questions as dataset pairs (the shard format
// `scn train` reads, docs/dataset_format.md): the DAgger step that turns
// what the planner asked its checker into training data.
//
// Object-pose questions become one pair each: the recorded scene cloud
// moved from B into the model frame M by the log's X_BM, the object's
// recorded cloud centred on its centroid (frame Q), the recorded poses as
// X_MQ = X_MB * X_BO * X_OQ, and the ground-truth labels. Configuration
// questions become one pair per scene and link, the way the engine asks
// about a configuration: each learned link's cloud at its forward-kinematics
// pose (and a held object's cloud at the hand), labelled per link.
//
// Frames: B the robot base, M the model frame (table top at z = 0), O a
// recorded object's cloud frame, Q its centroid frame. Units: metres.
#pragma once

#include <array>

#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/planning/query_log.h"
#include "core/robot/link_geometry.h"
#include "core/world/pair.h"

namespace scn::benchmarks {

struct QueryPairStats {
  int64_t pairs = 0, poses = 0, collisions = 0;
  int64_t unlabelled = 0;              // pose questions without labels
  int64_t configuration_questions = 0;  // not converted (no link clouds given)
  int64_t converted_configuration_questions = 0;
  int64_t unlabelled_configurations = 0;  // configuration questions without labels
  int64_t configuration_pairs = 0;        // of `pairs`, made from configurations
  int64_t extra_pairs = 0;  // of `pairs`, copies of one question kind (extra_copies)
};

struct QueryPairOptions {
  // The engine's link clouds (panda::SampleLinkPointClouds, link frames):
  // with them, configuration questions become per-link pairs; without, they
  // are only counted.
  const panda::LinkPointClouds* link_clouds = nullptr;
  // Poses kept in one configuration pair (one scene and link).
  int max_poses_per_pair = 2048;
  // Per question kind (planning::QuestionKind as index): besides its pair,
  // each pose question adds this many pairs holding only its items of that
  // kind, and each (scene, link) of the configuration pairs this many
  // holding only its configurations of that kind (with link_clouds), so a
  // kind the model answers worst weighs more in training than its share of
  // the recorded items (the recorded pairs are drawn uniformly). 0
  // everywhere: one pair per question, one per scene and link.
  std::array<int, planning::kNumQuestionKinds> extra_copies{};
};

// The pairs of `questions`' labelled pose questions (labels from `labels`,
// matched by question id), pair_index from `first_index` on.
// FailedPrecondition without X_BM in the log; DataLoss when a label record
// disagrees with its question's item count.
absl::StatusOr<std::vector<PairSample>> QueryPairs(const planning::QueryLog& questions,
                                                   const planning::QueryLog& labels,
                                                   uint64_t first_index = 0,
                                                   QueryPairStats* stats = nullptr,
                                                   const QueryPairOptions& options = {});

// The labelled recordings under `in_dir`: each directory holding
// questions.scnq and labels.scnq, at any depth, sorted. NotFound when
// `in_dir` cannot be read or holds none.
absl::StatusOr<std::vector<std::string>> LabelledRecordingDirs(const std::string& in_dir);

// Every recording under `in_dir` (each directory holding questions.scnq and
// labels.scnq, at any depth, in sorted order) into shards
// `out_dir`/queries-NNNNN.scnd of `pairs_per_shard` pairs, and
// `out_dir`/queries.json (the recordings and counts), configuration
// questions converted with the built-in link model's engine clouds (1,024
// points a link, seed 0, as RobotCollisionChecker samples them). The
// reader's and QueryPairs' errors; NotFound when no labelled recording is
// found.
// `extra_copies`: QueryPairOptions::extra_copies. InvalidArgument for a
// count outside [0, 16].
absl::StatusOr<QueryPairStats> ConvertRecordings(
    const std::string& in_dir, const std::string& out_dir, int pairs_per_shard = 256,
    const std::array<int, planning::kNumQuestionKinds>& extra_copies = {});

}  // namespace scn::benchmarks
