#include "core/planning/recording_scorer.h"

#include <spdlog/spdlog.h>

#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <system_error>
#include <utility>

#include "absl/strings/str_cat.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/robot/panda_model.h"

namespace scn::planning {

absl::StatusOr<std::unique_ptr<RecordingScorer>> RecordingScorer::Create(ConfigurationScorer* inner,
                                                                         RecordingOptions options) {
  if (inner == nullptr) return absl::InvalidArgumentError("RecordingScorer: no inner scorer");
  if (options.dir.empty() || options.max_poses_per_call < 1 ||
      options.max_configurations_per_call < 1) {
    return absl::InvalidArgumentError(
        "RecordingScorer: needs a directory and max_poses_per_call, "
        "max_configurations_per_call >= 1");
  }
  std::error_code ec;
  std::filesystem::create_directories(options.dir, ec);
  if (ec) {
    return absl::UnavailableError(
        absl::StrCat("RecordingScorer: cannot create ", options.dir, ": ", ec.message()));
  }
  SCN_ASSIGN_OR_RETURN(std::unique_ptr<QueryLogWriter> writer,
                       QueryLogWriter::Create(options.dir + "/" + kQuestionsFile));
  std::unique_ptr<RecordingScorer> s(new RecordingScorer(inner, options, std::move(writer)));
  nlohmann::json info = {{"format", "scn-query-log"},
                         {"version", kQueryLogVersion},
                         {"max_poses_per_call", options.max_poses_per_call},
                         {"max_configurations_per_call", options.max_configurations_per_call},
                         {"seed", options.seed},
                         {"threshold", inner->threshold()}};
  s->Enqueue(RecordType::kInfo, info.dump());
  if (options.X_BM) s->Enqueue(RecordType::kModelFrame, EncodeModelFrame(*options.X_BM));
  return s;
}

RecordingScorer::RecordingScorer(ConfigurationScorer* inner, RecordingOptions options,
                                 std::unique_ptr<QueryLogWriter> writer)
    : ForwardingScorer(inner), options_(std::move(options)), writer_(std::move(writer)) {
  thread_ = std::thread([this] { WriterLoop(); });
}

RecordingScorer::~RecordingScorer() {
  const absl::Status st = Close();
  if (!st.ok()) spdlog::warn("query recording: {}", st.ToString());
}

void RecordingScorer::SetQuestionKinds(QuestionKinds kinds) {
  if (kinds.poses.empty()) kinds.poses = {QuestionKind::kOther};
  if (kinds.configurations.empty()) kinds.configurations = {QuestionKind::kOther};
  std::lock_guard<std::mutex> lock(mu_);
  kinds_ = std::move(kinds);
}

void RecordingScorer::NoteNextScene(SceneNote note) {
  std::lock_guard<std::mutex> lock(mu_);
  next_note_ = note;
}

void RecordingScorer::MarkEvent(const std::string& name) {
  EventRecord r;
  {
    std::lock_guard<std::mutex> lock(mu_);
    r.before_question_id = next_question_id_;
  }
  r.name = name;
  Enqueue(RecordType::kEvent, EncodeEvent(r));
}

absl::Status RecordingScorer::Close() {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closed_) return write_status_;
    closing_ = true;
  }
  wake_.notify_all();
  if (thread_.joinable()) thread_.join();
  const absl::Status close = writer_->Close();
  std::lock_guard<std::mutex> lock(mu_);
  closed_ = true;
  if (write_status_.ok()) write_status_ = close;
  return write_status_;
}

RecordingScorer::Counts RecordingScorer::counts() const {
  std::lock_guard<std::mutex> lock(mu_);
  return counts_;
}

std::string RecordingScorer::path() const { return options_.dir + "/" + kQuestionsFile; }

void RecordingScorer::Enqueue(RecordType type, std::string payload) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closing_) return;
    queue_.emplace_back(type, std::move(payload));
  }
  wake_.notify_one();
}

void RecordingScorer::EnqueueQuestion(RecordType type, std::string payload, int64_t asked,
                                      int64_t recorded) const {
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++counts_.questions;
    counts_.items_asked += asked;
    counts_.items_recorded += recorded;
  }
  Enqueue(type, std::move(payload));
}

void RecordingScorer::WriterLoop() {
  std::unique_lock<std::mutex> lock(mu_);
  for (;;) {
    wake_.wait(lock, [this] { return closing_ || !queue_.empty(); });
    if (queue_.empty()) return;  // closing and drained
    std::pair<RecordType, std::string> record = std::move(queue_.front());
    queue_.pop_front();
    lock.unlock();
    const absl::Status st = writer_->Append(record.first, record.second);
    lock.lock();
    if (!st.ok() && write_status_.ok()) {
      write_status_ = st;
      spdlog::warn("query recording stops being complete: {}", st.ToString());
    }
  }
}

std::vector<uint32_t> RecordingScorer::Subsample(int64_t n, int max, uint64_t question_id) const {
  std::vector<uint32_t> index;
  if (n <= max) {
    index.resize(static_cast<size_t>(n));
    for (int64_t i = 0; i < n; ++i) index[i] = static_cast<uint32_t>(i);
    return index;
  }
  // Floyd's draw of `max` distinct items: O(max log max) whatever n is.
  Rng rng(Rng::Mix(options_.seed, question_id));
  std::set<uint32_t> chosen;
  for (int64_t j = n - max; j < n; ++j) {
    const uint32_t t = static_cast<uint32_t>(rng.UniformInt(0, j));
    chosen.insert(chosen.count(t) ? static_cast<uint32_t>(j) : t);
  }
  return {chosen.begin(), chosen.end()};
}

absl::Status RecordingScorer::SetScene(const float* cloud_B, int64_t n) {
  SCN_RETURN_IF_ERROR(inner()->SetScene(cloud_B, n));
  uint64_t scene_id = 0;
  std::optional<SceneNote> note;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closing_) return absl::OkStatus();
    scene_id = has_scene_ ? scene_id_ + 1 : 0;
    scene_id_ = scene_id;
    has_scene_ = true;
    ++counts_.scenes;
    note.swap(next_note_);
  }
  Enqueue(RecordType::kScene, EncodeScene(scene_id, cloud_B, n));
  if (note) {
    note->scene_id = scene_id;
    Enqueue(RecordType::kSceneNote, EncodeSceneNote(*note));
  }
  return absl::OkStatus();
}

absl::StatusOr<ObjectHandle> RecordingScorer::AddObject(const float* cloud_O, int64_t n) {
  SCN_ASSIGN_OR_RETURN(ObjectHandle handle, inner()->AddObject(cloud_O, n));
  ObjectRecord r;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closing_) return handle;
    r.object_id = next_object_id_++;
    object_ids_[handle.id] = r.object_id;
    ++counts_.objects;
  }
  r.handle = handle.id;
  r.cloud_O.assign(cloud_O, cloud_O + 3 * n);
  Enqueue(RecordType::kObject, EncodeObject(r));
  return handle;
}

absl::Status RecordingScorer::ReleaseObject(const ObjectHandle& object) {
  return inner()->ReleaseObject(object);
}

absl::Status RecordingScorer::ScoreObjectPoses(const ObjectHandle& object, const float* poses_B,
                                               int64_t n, float* probabilities,
                                               uint8_t* out_of_volume) const {
  SCN_RETURN_IF_ERROR(inner()->ScoreObjectPoses(object, poses_B, n, probabilities, out_of_volume));
  PoseQuestion r;
  std::vector<QuestionKind> pattern;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closing_) return absl::OkStatus();
    const auto it = object_ids_.find(object.id);
    // The inner scorer knew the handle, this recorder did not (it was made
    // before recording began): its poses cannot be labelled, so skip them.
    if (it == object_ids_.end() || !has_scene_) return absl::OkStatus();
    r.question_id = next_question_id_++;
    r.scene_id = scene_id_;
    r.object_id = it->second;
    pattern = kinds_.poses;
  }
  r.num_asked = static_cast<uint64_t>(n);
  r.index = Subsample(n, options_.max_poses_per_call, r.question_id);
  const size_t m = r.index.size();
  r.kinds.resize(m);
  r.poses_B.resize(12 * m);
  r.probabilities.resize(m);
  r.out_of_volume.resize(m);
  for (size_t k = 0; k < m; ++k) {
    const uint32_t i = r.index[k];
    r.kinds[k] = static_cast<uint8_t>(pattern[i % pattern.size()]);
    std::copy(poses_B + 12 * i, poses_B + 12 * (i + 1), &r.poses_B[12 * k]);
    r.probabilities[k] = probabilities[i];
    r.out_of_volume[k] = out_of_volume[i];
  }
  EnqueueQuestion(RecordType::kPoseQuestion, EncodePoseQuestion(r), n, static_cast<int64_t>(m));
  return absl::OkStatus();
}

absl::Status RecordingScorer::ScoreConfigurations(const ConfigurationQuery& query,
                                                  RobotResult* result) const {
  SCN_RETURN_IF_ERROR(inner()->ScoreConfigurations(query, result));
  ConfigQuestion r;
  std::vector<QuestionKind> pattern;
  {
    std::lock_guard<std::mutex> lock(mu_);
    if (closing_ || !has_scene_) return absl::OkStatus();
    r.held_object_id = -1;
    if (query.held.valid()) {
      const auto it = object_ids_.find(query.held.id);
      if (it == object_ids_.end()) return absl::OkStatus();  // as for poses
      r.held_object_id = static_cast<int64_t>(it->second);
    }
    r.question_id = next_question_id_++;
    r.scene_id = scene_id_;
    pattern = kinds_.configurations;
  }
  const int64_t Q = query.num_configs;
  r.X_HO = query.X_HO;
  r.self_collision = query.self_collision;
  r.num_asked = static_cast<uint64_t>(Q);
  r.index = Subsample(Q, options_.max_configurations_per_call, r.question_id);
  const size_t m = r.index.size();
  r.kinds.resize(m);
  r.joints.resize(7 * m);
  r.openings.resize(m);
  r.probabilities.resize(m);
  r.out_of_volume.resize(m);
  r.self_collides.assign(m, 0);
  r.within_limits.resize(m);
  for (size_t k = 0; k < m; ++k) {
    const uint32_t i = r.index[k];
    r.kinds[k] = static_cast<uint8_t>(pattern[i % pattern.size()]);
    std::copy(query.joints + 7 * i, query.joints + 7 * (i + 1), &r.joints[7 * k]);
    r.openings[k] = query.num_openings == 0   ? panda::kMaxOpening
                    : query.num_openings == 1 ? query.openings[0]
                                              : query.openings[i];
    // The result's optional vectors may be empty (a scorer that skipped
    // the check): 0 then, as the query log documents.
    r.probabilities[k] = result->probabilities[i];
    r.out_of_volume[k] = result->out_of_volume.size() > i ? result->out_of_volume[i] : 0;
    r.self_collides[k] = result->self_collision.size() > i ? result->self_collision[i] : 0;
    r.within_limits[k] = result->within_limits.size() > i ? result->within_limits[i] : 1;
  }
  EnqueueQuestion(RecordType::kConfigQuestion, EncodeConfigQuestion(r), Q, static_cast<int64_t>(m));
  return absl::OkStatus();
}

void TagQuestions(ConfigurationScorer* scorer, QuestionKinds kinds) {
  if (auto* recording = dynamic_cast<RecordingScorer*>(scorer)) {
    recording->SetQuestionKinds(std::move(kinds));
  }
}

void NoteNextScene(ConfigurationScorer* scorer, SceneNote note) {
  if (auto* recording = dynamic_cast<RecordingScorer*>(scorer)) recording->NoteNextScene(note);
}

void MarkEvent(ConfigurationScorer* scorer, const std::string& name) {
  if (auto* recording = dynamic_cast<RecordingScorer*>(scorer)) recording->MarkEvent(name);
}

}  // namespace scn::planning
