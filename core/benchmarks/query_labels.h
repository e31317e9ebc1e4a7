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
#include <optional>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/planning/query_log.h"
#include "core/robot/link_geometry.h"
#include "core/world/collision.h"
#include "core/world/workcell_layout.h"

namespace scn::benchmarks {

struct QuestionGroundTruth {
  const CollisionScene* scene_W = nullptr;  // the table and the true objects, in W
  Pose X_WB = Pose::Identity();
  // True meshes of recorded objects (ObjectRecord::object_id) in their
  // cloud frame O: the gripper in its hand frame, a held object about its
  // cloud's centroid. A question about an object without one is skipped.
  std::map<uint64_t, std::shared_ptr<const CollisionMesh>> meshes_O;
  // Per recorded scene id, a scene to label its questions against instead
  // of scene_W (one that leaves out what that scene's cloud left out).
  std::map<uint64_t, std::shared_ptr<const CollisionScene>> scenes_W;
  // Questions with an id at or past this are not labelled: the world they
  // were asked about is gone (objects moved).
  uint64_t before_question = UINT64_MAX;
};

struct LabelStats {
  int64_t questions = 0;  // labelled
  int64_t skipped = 0;    // no mesh for their object or held object
  int64_t late = 0;       // at or past before_question
  int64_t items = 0, collisions = 0;
};

// Labels `log`'s questions (pose questions, then configuration questions,
// each in file order). InvalidArgument without a scene.
absl::StatusOr<std::vector<planning::QuestionLabels>> LabelQuestions(
    const planning::QueryLog& log, const QuestionGroundTruth& truth,
    const panda::LinkCollisionModel& links, LabelStats* stats = nullptr);

// The truth of a simulated episode at its start. The simulator moves an
// object only when the gripper holds it (a grasp, a release, a drop), so
// until the gripper first closes the scene is the one the episode began
// with; the questions asked after that are about a world that is gone and
// the driver serves no history to rebuild it.
struct EpisodeStartTruth {
  std::optional<TableLayout> table_W;  // none: no table
  struct Object {
    std::shared_ptr<const CollisionMesh> mesh_O;
    Pose X_WO = Pose::Identity();
  };
  std::vector<Object> objects_W;  // the true meshes at their start poses in W
  Pose X_WB = Pose::Identity();
  // The gripper's mesh in the hand frame (recorded object 0, grasp
  // selection's, open at the sampler's opening).
  std::shared_ptr<const CollisionMesh> gripper_H;
};

// Labels `log`'s questions asked before its first gripper-close event (all
// of them without one), each against the start scene less what its scene's
// note says the cloud left out: the table, and the target (the true object
// nearest the note's target centroid) when it was out. A scene without a
// note is labelled whole. Questions past the close count as `late`.
absl::StatusOr<std::vector<planning::QuestionLabels>> LabelEpisodeStart(
    const planning::QueryLog& log, const EpisodeStartTruth& start,
    const panda::LinkCollisionModel& links, LabelStats* stats = nullptr);

// Reads `dir`/questions.scnq, labels it with LabelEpisodeStart and writes
// `dir`/labels.scnq.
absl::StatusOr<LabelStats> LabelEpisodeRecording(const std::string& dir,
                                                 const EpisodeStartTruth& start,
                                                 const panda::LinkCollisionModel& links);

// Writes labels as a query log of label records (labels.scnq's format).
absl::Status WriteLabels(const std::string& path,
                         const std::vector<planning::QuestionLabels>& labels);

// Reads `dir`/questions.scnq, labels it and writes `dir`/labels.scnq beside
// it. The reader's errors (a truncated log is labelled as far as it goes).
absl::StatusOr<LabelStats> LabelRecording(const std::string& dir, const QuestionGroundTruth& truth,
                                          const panda::LinkCollisionModel& links);

}  // namespace scn::benchmarks
