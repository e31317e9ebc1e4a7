// The planner's recorded collision questions on disk: the query log, a
// sibling of the dataset shard format (docs/dataset_format.md, "Query log").
// The shard format holds object poses in the model frame M and nothing else;
// these records also hold robot configurations, the scene in the robot base
// frame B, and the checker's answers, so they have a container of their own.
//
// A log is one file of CRC-checked records appended as they come, so a
// planner that dies mid-episode leaves every complete record readable:
// scenes (once per SetScene), objects (once per AddObject), pose and
// configuration questions that name the scene and object they were asked
// against, and, in a separate file beside it, labels for those questions.
//
// Frames: B the robot base, O an object's cloud frame, H the hand. Units:
// metres and radians. Layouts as in configuration_scorer.h.
#pragma once

#include <cstdint>
#include <cstdio>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn::planning {

constexpr uint32_t kQueryLogVersion = 1;
// File names inside a recording directory.
inline constexpr char kQuestionsFile[] = "questions.scnq";
inline constexpr char kLabelsFile[] = "labels.scnq";

// What the planner was asking when it called the scorer. Stored as one
// byte per recorded pose or configuration; values are stable.
enum class QuestionKind : uint8_t {
  kOther = 0,
  kGripperAtGrasp = 1,        // the open gripper alone at a grasp pose
  kGripperApproach = 2,       // the gripper on the approach (pre-grasp and between)
  kArmAtGrasp = 3,            // the arm at the grasp and pre-grasp configurations
  kMppiRollouts = 4,          // MPPI rollout configurations
  kPlacementObjectPoses = 5,  // the held object alone at candidate placements
  kPlacementArm = 6,          // the arm holding it at those placements
};
inline constexpr int kNumQuestionKinds = 7;
// "other", "gripper_at_grasp", "gripper_approach", "arm_at_grasp",
// "mppi_rollouts", "placement_object_poses", "placement_arm".
const char* QuestionKindName(QuestionKind kind);
absl::StatusOr<QuestionKind> ParseQuestionKind(const std::string& name);

// Record types (uint32 on disk).
enum class RecordType : uint32_t {
  kInfo = 0,          // JSON: recorder options, the scorer's threshold
  kScene = 1,         // SceneRecord
  kObject = 2,        // ObjectRecord
  kPoseQuestion = 3,  // PoseQuestion
  kConfigQuestion = 4,
  kLabels = 5,  // QuestionLabels (labels file)
  kSceneNote = 6,   // SceneNote: what the next scene left out
  kEvent = 7,       // EventRecord: a point in the episode between questions
  kModelFrame = 8,  // the checker's model frame: X_BM
};

// What a scene cloud holds besides the background and the non-target
// objects, as its caller (the policy) says: labels that leave out what the
// cloud left out ask the question the planner asked.
enum class SceneTarget : uint8_t {
  kNone = 0,      // the target is out (grasp selection, the reach, placement)
  kSurface = 1,   // its completed surface is in
  kMeasured = 2,  // its measured points are in
};
struct SceneNote {
  uint64_t scene_id = 0;  // the scene it describes (the next SetScene's)
  bool with_table = true;
  SceneTarget target = SceneTarget::kNone;
  bool has_target = false;
  Vec3 target_centroid_B = Vec3::Zero();  // metres, B; valid when has_target
};

// An event the planner marks between questions: `before_question_id` is the
// id the next question gets. "gripper-close": the gripper closes on the
// target, so from there on objects may move (the world the earlier
// questions were asked about may be gone).
inline constexpr char kEventGripperClose[] = "gripper-close";
// "gripper-open": a gripper move (open for the reach, after a miss, the
// release). With the closes, one event per gripper command, in order.
inline constexpr char kEventGripperOpen[] = "gripper-open";
struct EventRecord {
  uint64_t before_question_id = 0;
  std::string name;
};

struct SceneRecord {
  uint64_t scene_id = 0;       // 0, 1, ... in SetScene order
  std::vector<float> cloud_B;  // n x 3
};

struct ObjectRecord {
  uint64_t object_id = 0;      // 0, 1, ... in AddObject order
  std::string handle;          // the inner scorer's handle, for logs
  std::vector<float> cloud_O;  // n x 3
};

// One ScoreObjectPoses call: `num_asked` poses, of which the m at `index`
// (increasing) are recorded.
struct PoseQuestion {
  uint64_t question_id = 0;  // 0, 1, ... over pose and configuration calls
  uint64_t scene_id = 0;
  uint64_t object_id = 0;
  uint64_t num_asked = 0;
  std::vector<uint32_t> index;         // m
  std::vector<uint8_t> kinds;          // m QuestionKind
  std::vector<float> poses_B;          // m x 12 (pose_rows.h)
  std::vector<float> probabilities;    // m, the inner scorer's answers
  std::vector<uint8_t> out_of_volume;  // m
};

// One ScoreConfigurations call, subsampled the same way.
struct ConfigQuestion {
  uint64_t question_id = 0;
  uint64_t scene_id = 0;
  int64_t held_object_id = -1;  // -1: nothing in the hand
  Pose X_HO = Pose::Identity();
  bool self_collision = true;  // the query's flag
  uint64_t num_asked = 0;
  std::vector<uint32_t> index;         // m
  std::vector<uint8_t> kinds;          // m QuestionKind
  std::vector<double> joints;          // m x 7, radians
  std::vector<double> openings;        // m, metres (a query without openings: fully open)
  std::vector<float> probabilities;    // m
  std::vector<uint8_t> out_of_volume;  // m
  std::vector<uint8_t> self_collides;  // m (0 when the query skipped the check)
  std::vector<uint8_t> within_limits;  // m
  // Per-link answers, m x num_links (the learned links, then a held object),
  // when the questions were asked again with them (RescoreQuestions in
  // core/benchmarks); never written to or read from a file.
  int num_links = 0;
  std::vector<float> link_probabilities;
};

// Ground-truth labels of one question's recorded items (same order).
struct QuestionLabels {
  uint64_t question_id = 0;
  std::vector<uint8_t> labels;  // m, 1 = collision
  // Configurations only: m x num_links, configuration-major; the learned
  // links in panda::kLearnedLinks order, then the held object when held.
  int num_links = 0;
  std::vector<uint8_t> link_labels;
};

// Everything in a questions file, in file order within each kind.
struct QueryLog {
  std::string info_json;
  std::vector<SceneRecord> scenes;
  std::vector<ObjectRecord> objects;
  std::vector<PoseQuestion> pose_questions;
  std::vector<ConfigQuestion> config_questions;
  std::vector<QuestionLabels> labels;
  std::vector<SceneNote> scene_notes;
  std::vector<EventRecord> events;
  bool has_X_BM = false;
  Pose X_BM = Pose::Identity();  // the checker's model frame M in B
  bool truncated = false;  // the file ended inside a record (a killed writer)
};

// Record payloads (without the container's type, length and CRC).
std::string EncodeScene(const SceneRecord& r);
// The same from the caller's cloud (n x 3), one copy.
std::string EncodeScene(uint64_t scene_id, const float* cloud_B, int64_t n);
std::string EncodeObject(const ObjectRecord& r);
std::string EncodePoseQuestion(const PoseQuestion& r);
std::string EncodeConfigQuestion(const ConfigQuestion& r);
std::string EncodeLabels(const QuestionLabels& r);
std::string EncodeSceneNote(const SceneNote& r);
std::string EncodeEvent(const EventRecord& r);
std::string EncodeModelFrame(const Pose& X_BM);

// Appends framed records to a file: the header on open, then each record as
// uint32 type, uint64 length, payload, uint32 CRC-32 of the three. Not
// thread-safe; RecordingScorer calls it from its writer thread only.
class QueryLogWriter {
 public:
  // Creates (truncates) `path`. Unavailable when it cannot be opened.
  static absl::StatusOr<std::unique_ptr<QueryLogWriter>> Create(const std::string& path);
  ~QueryLogWriter();
  absl::Status Append(RecordType type, const std::string& payload);
  absl::Status Close();  // flushes; idempotent

 private:
  explicit QueryLogWriter(std::string path, std::FILE* f) : path_(std::move(path)), file_(f) {}
  std::string path_;
  std::FILE* file_;
};

// Reads a questions or labels file. InvalidArgument for a bad header or
// version, DataLoss for a CRC mismatch or a malformed record (naming the
// file and offset); a file that ends inside a record reads up to it, with
// `truncated` set.
absl::StatusOr<QueryLog> ReadQueryLog(const std::string& path);

}  // namespace scn::planning
