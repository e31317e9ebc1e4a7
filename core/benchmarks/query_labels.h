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
  // Labelled: the questions with ids in [from_question, before_question).
  // One before it belongs to another truth (an earlier world) and is
  // neither labelled nor counted; one at or past before_question is not
  // labelled (the world it was asked about is gone) and counts as late.
  uint64_t from_question = 0;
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

// The truth of a simulated episode: the world it began with and the world
// after each of its gripper commands. The simulator moves an object only at
// those (a grasp takes it into the hand, a release lets it come to rest, a
// drop or a fall off the table happen there too), so the world at a
// question is the start, or the world after the last gripper command before
// it.
struct EpisodeTruth {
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
  // The world after one gripper command (the driver's GroundTruth.history).
  struct AfterCommand {
    bool grasp = false;      // a gripper grasp (else a move)
    std::vector<Pose> X_WO;  // per object of objects_W, same order
    std::vector<bool> out;   // per object: fallen off the table (out of the scene)
    int held = -1;           // the object in the hand, -1 none
    Pose X_HO = Pose::Identity();  // it in the hand frame H
  };
  // In command order; empty: only the start is known.
  std::vector<AfterCommand> history;
};

struct EpisodeLabelStats : LabelStats {
  int segments = 0;  // worlds questions were labelled against (the start is one)
  // The recording's gripper events disagree with the history (count or
  // kind): only the questions before the first of them are labelled.
  bool history_mismatch = false;
};

// Labels `log`'s questions, each against the world it was asked about: the
// n-th gripper event of the log (gripper-close, gripper-open) is matched to
// the n-th command of `truth.history`, and a question asked after it is
// labelled against that command's world. Each scene is the world less what
// its note says the cloud left out: the table, and the target (the true
// object nearest the note's target centroid) when it was out; the object in
// the hand is never in the scene. A held-object question (a configuration
// holding recorded object r with the planner's X_HO, or object r's poses)
// is labelled with the true held object's mesh in r's frame,
// X_OrO = X_HOr^-1 X_HO (the planner's estimate against the truth), so a
// held object that sits other than the planner believes is labelled where
// it really is. Questions past the last world known (a history shorter
// than the events: commands that never reached the driver) count as
// `late`.
absl::StatusOr<std::vector<planning::QuestionLabels>> LabelEpisode(
    const planning::QueryLog& log, const EpisodeTruth& truth,
    const panda::LinkCollisionModel& links, EpisodeLabelStats* stats = nullptr);

// Reads `dir`/questions.scnq, labels it with LabelEpisode and writes
// `dir`/labels.scnq.
absl::StatusOr<EpisodeLabelStats> LabelEpisodeRecording(const std::string& dir,
                                                        const EpisodeTruth& truth,
                                                        const panda::LinkCollisionModel& links);

// Writes labels as a query log of label records (labels.scnq's format).
absl::Status WriteLabels(const std::string& path,
                         const std::vector<planning::QuestionLabels>& labels);

// Reads `dir`/questions.scnq, labels it and writes `dir`/labels.scnq beside
// it. The reader's errors (a truncated log is labelled as far as it goes).
absl::StatusOr<LabelStats> LabelRecording(const std::string& dir, const QuestionGroundTruth& truth,
                                          const panda::LinkCollisionModel& links);

}  // namespace scn::benchmarks
