// Ground-truth labels for the planner's recorded questions (the query log a
// planning::RecordingScorer writes): every recorded object pose and robot
// configuration labelled exactly by FCL against the scene's true geometry,
// the dataset labeller's rule (CollisionScene::Collides: contact,
// penetration and containment collide; the table counts). Configurations
// are labelled per learned link and held object (RobotGroundTruth); the
// configuration collides when any of them does. Self-collision is the
// engine's capsule check, recorded as answered, and not labelled here.
//
// Frames: W the ground truth's world (CollisionScene's, the table top at
// z = 0), B the robot base (X_WB places it; the recorded poses and scenes
// are in B), O a recorded object's cloud frame (the frame its true mesh
// must be given in). Units: metres and radians.
#pragma once

#include <cstdint>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/planning/query_log.h"
#include "core/robot/link_geometry.h"
#include "core/world/collision.h"

namespace scn::benchmarks {

struct QuestionGroundTruth {
  const CollisionScene* scene_W = nullptr;  // the table and the true objects, in W
  Pose X_WB = Pose::Identity();
  // True meshes of recorded objects (ObjectRecord::object_id) in their
  // cloud frame O: the gripper in its hand frame, a held object about its
  // cloud's centroid. A question about an object without one is skipped.
  std::map<uint64_t, std::shared_ptr<const CollisionMesh>> meshes_O;
};

struct LabelStats {
  int64_t questions = 0;  // labelled
  int64_t skipped = 0;    // no mesh for their object or held object
  int64_t items = 0, collisions = 0;
};

// Labels `log`'s questions (pose questions, then configuration questions,
// each in file order). InvalidArgument without a scene.
absl::StatusOr<std::vector<planning::QuestionLabels>> LabelQuestions(
    const planning::QueryLog& log, const QuestionGroundTruth& truth,
    const panda::LinkCollisionModel& links, LabelStats* stats = nullptr);

// Writes labels as a query log of label records (labels.scnq's format).
absl::Status WriteLabels(const std::string& path,
                         const std::vector<planning::QuestionLabels>& labels);

// Reads `dir`/questions.scnq, labels it and writes `dir`/labels.scnq beside
// it. The reader's errors (a truncated log is labelled as far as it goes).
absl::StatusOr<LabelStats> LabelRecording(const std::string& dir, const QuestionGroundTruth& truth,
                                          const panda::LinkCollisionModel& links);

}  // namespace scn::benchmarks
