// A ConfigurationScorer that records every question the planner asks: a
// decorator over any other scorer (in process or the service's) that
// forwards each call unchanged, answers included, and writes what was asked
// and answered to a query log (query_log.h, docs/dataset_format.md) in a
// directory, so the questions can be labelled by ground truth later
// (core/benchmarks/query_labels.h) and the model fine-tuned on them.
//
// Volume: a scene cloud is recorded once per SetScene and an object cloud
// once per AddObject; each Score* call records at most max_poses_per_call or
// max_configurations_per_call of its items, drawn without replacement by a
// seeded stream (seed, question id), so recordings are reproducible.
//
// Cost on the caller's thread: copying the recorded items into a record;
// file writes and CRCs happen on a writer thread (Close drains it). A
// recording error (a full disk) never changes an answer: it is logged once
// and returned by Close.
//
// Thread safety: as ConfigurationScorer's. Question kinds are the scorer's
// state: a Score* call takes the kinds set before it, so set them from the
// thread that asks (the policy's).
#pragma once

#include <atomic>
#include <condition_variable>
#include <cstdint>
#include <deque>
#include <map>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/planning/forwarding_scorer.h"
#include "core/planning/query_log.h"

namespace scn::planning {

struct RecordingOptions {
  std::string dir;                       // created if missing; questions.scnq is written there
  int max_poses_per_call = 512;          // >= 1
  int max_configurations_per_call = 64;  // >= 1 (an MPPI call asks thousands)
  uint64_t seed = 0;                     // the subsampling stream
  // The checker's model frame M in B, recorded so the questions can become
  // dataset pairs (which are in M); none: not recorded.
  std::optional<Pose> X_BM;
};

// What the next Score* calls are asking, per recorded item: item i of a
// call gets pattern[i % pattern.size()], so a batch that interleaves
// question kinds (grasp selection's gripper at the grasp, then along its
// approach, candidate by candidate) is tagged from outside the module.
struct QuestionKinds {
  std::vector<QuestionKind> poses = {QuestionKind::kOther};
  std::vector<QuestionKind> configurations = {QuestionKind::kOther};
  static QuestionKinds All(QuestionKind kind) { return {{kind}, {kind}}; }
};

class RecordingScorer : public ForwardingScorer {
 public:
  // InvalidArgument for bad options or a null inner scorer, Unavailable when
  // the directory or file cannot be created. `inner` must outlive this.
  static absl::StatusOr<std::unique_ptr<RecordingScorer>> Create(ConfigurationScorer* inner,
                                                                 RecordingOptions options);
  ~RecordingScorer() override;

  // The kinds of the next calls (until changed). Empty patterns are kOther.
  void SetQuestionKinds(QuestionKinds kinds);
  void SetQuestionKind(QuestionKind kind) { SetQuestionKinds(QuestionKinds::All(kind)); }
  // What the next SetScene's cloud holds (recorded with it; its scene_id is
  // filled in then). One note per SetScene; a scene without one has none.
  void NoteNextScene(SceneNote note);
  // Records `name` between the questions asked so far and the next.
  void MarkEvent(const std::string& name);

  // Writes what is buffered and closes the file; the first recording error,
  // if any. Calls after Close forward unrecorded. Idempotent.
  absl::Status Close();

  struct Counts {
    int64_t scenes = 0, objects = 0, questions = 0;
    int64_t items_asked = 0, items_recorded = 0;
  };
  Counts counts() const;
  std::string path() const;

  absl::Status SetScene(const float* cloud_B, int64_t n) override;
  absl::StatusOr<ObjectHandle> AddObject(const float* cloud_O, int64_t n) override;
  absl::Status ReleaseObject(const ObjectHandle& object) override;
  absl::Status ScoreConfigurations(const ConfigurationQuery& query,
                                   RobotResult* result) const override;
  absl::Status ScoreObjectPoses(const ObjectHandle& object, const float* poses_B, int64_t n,
                                float* probabilities, uint8_t* out_of_volume) const override;
  // Not the inner scorer's trajectory query: the interface's default, which
  // asks every interpolated check as configurations through this scorer, so
  // MPPI's rollouts are recorded as the questions they are.
  absl::Status ScoreTrajectories(const TrajectoryScoringQuery& query,
                                 TrajectoryResult* result) const override {
    return ConfigurationScorer::ScoreTrajectories(query, result);
  }

 private:
  RecordingScorer(ConfigurationScorer* inner, RecordingOptions options,
                  std::unique_ptr<QueryLogWriter> writer);
  void Enqueue(RecordType type, std::string payload) const;
  // Enqueue, counting a question of `asked` items, `recorded` of them kept.
  void EnqueueQuestion(RecordType type, std::string payload, int64_t asked, int64_t recorded) const;
  void WriterLoop();
  // Which of n items a call records (increasing), and its question id.
  std::vector<uint32_t> Subsample(int64_t n, int max, uint64_t question_id) const;

  RecordingOptions options_;

  mutable std::mutex mu_;  // everything below
  QuestionKinds kinds_;
  std::optional<SceneNote> next_note_;
  uint64_t scene_id_ = 0;
  bool has_scene_ = false;
  uint64_t next_object_id_ = 0;
  std::map<std::string, uint64_t> object_ids_;  // handle id -> latest object id
  mutable uint64_t next_question_id_ = 0;
  mutable Counts counts_;
  mutable std::deque<std::pair<RecordType, std::string>> queue_;
  mutable std::condition_variable wake_;
  bool closing_ = false;
  bool closed_ = false;
  absl::Status write_status_;

  std::unique_ptr<QueryLogWriter> writer_;
  std::thread thread_;
};

// Sets the kinds on `scorer` when it records (a RecordingScorer); a no-op
// for any other scorer, so callers tag their questions unconditionally.
void TagQuestions(ConfigurationScorer* scorer, QuestionKinds kinds);
// The same for NoteNextScene and MarkEvent.
void NoteNextScene(ConfigurationScorer* scorer, SceneNote note);
void MarkEvent(ConfigurationScorer* scorer, const std::string& name);

}  // namespace scn::planning
