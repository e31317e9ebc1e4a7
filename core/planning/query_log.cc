#include "core/planning/query_log.h"

#include <zlib.h>

#include <cstring>
#include <fstream>
#include <iterator>
#include <type_traits>

#include "absl/strings/str_cat.h"
#include "core/common/status.h"

namespace scn::planning {
namespace {

constexpr char kMagic[8] = {'S', 'C', 'N', 'Q', 'L', 'O', 'G', '1'};
constexpr size_t kHeaderBytes = 16;  // magic, version, reserved
// The framing around a payload: type, length before it, CRC after it.
constexpr size_t kFrameBytes = 4 + 8 + 4;

// Little-endian hosts only (every target of this project); the static check
// keeps a port from writing other bytes silently.
static_assert(sizeof(float) == 4 && sizeof(double) == 8);

template <typename T>
void Put(std::string* out, T v) {
  static_assert(std::is_trivially_copyable_v<T>);
  out->append(reinterpret_cast<const char*>(&v), sizeof(T));
}
template <typename T>
void PutArray(std::string* out, const std::vector<T>& v) {
  Put<uint64_t>(out, v.size());
  out->append(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(T));
}
void PutString(std::string* out, const std::string& s) {
  Put<uint64_t>(out, s.size());
  out->append(s);
}
void PutPose(std::string* out, const Pose& X) {
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) Put<double>(out, X.matrix()(r, c));
}

// Reads fields off one payload; every read checks the bounds.
class Cursor {
 public:
  Cursor(const std::string& data, std::string where) : data_(data), where_(std::move(where)) {}
  template <typename T>
  absl::Status Get(T* v) {
    if (pos_ + sizeof(T) > data_.size()) return Short();
    std::memcpy(v, data_.data() + pos_, sizeof(T));
    pos_ += sizeof(T);
    return absl::OkStatus();
  }
  template <typename T>
  absl::Status GetArray(std::vector<T>* v) {
    uint64_t n = 0;
    SCN_RETURN_IF_ERROR(Get(&n));
    if (n > (data_.size() - pos_) / sizeof(T)) return Short();
    v->resize(n);
    std::memcpy(v->data(), data_.data() + pos_, n * sizeof(T));
    pos_ += n * sizeof(T);
    return absl::OkStatus();
  }
  absl::Status GetString(std::string* s) {
    std::vector<char> v;
    SCN_RETURN_IF_ERROR(GetArray(&v));
    s->assign(v.begin(), v.end());
    return absl::OkStatus();
  }
  absl::Status GetPose(Pose* X) {
    Eigen::Matrix4d m = Eigen::Matrix4d::Identity();
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 4; ++c) SCN_RETURN_IF_ERROR(Get(&m(r, c)));
    X->matrix() = m;
    return absl::OkStatus();
  }
  absl::Status Done() const {
    if (pos_ != data_.size()) return absl::DataLossError(absl::StrCat(where_, ": trailing bytes"));
    return absl::OkStatus();
  }
  const std::string& where() const { return where_; }

 private:
  absl::Status Short() const {
    return absl::DataLossError(absl::StrCat(where_, ": record too short"));
  }
  const std::string& data_;
  std::string where_;
  size_t pos_ = 0;
};

// Every per-item array of a question has the index's length.
absl::Status CheckItems(const Cursor& c, size_t m, std::initializer_list<size_t> sizes) {
  for (size_t s : sizes) {
    if (s != m) return absl::DataLossError(absl::StrCat(c.where(), ": item arrays disagree"));
  }
  return absl::OkStatus();
}

absl::Status DecodeRecord(RecordType type, const std::string& payload, const std::string& where,
                          QueryLog* log) {
  Cursor c(payload, where);
  switch (type) {
    case RecordType::kInfo:
      log->info_json = payload;
      return absl::OkStatus();
    case RecordType::kScene: {
      SceneRecord r;
      SCN_RETURN_IF_ERROR(c.Get(&r.scene_id));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.cloud_B));
      log->scenes.push_back(std::move(r));
      break;
    }
    case RecordType::kObject: {
      ObjectRecord r;
      SCN_RETURN_IF_ERROR(c.Get(&r.object_id));
      SCN_RETURN_IF_ERROR(c.GetString(&r.handle));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.cloud_O));
      log->objects.push_back(std::move(r));
      break;
    }
    case RecordType::kPoseQuestion: {
      PoseQuestion r;
      SCN_RETURN_IF_ERROR(c.Get(&r.question_id));
      SCN_RETURN_IF_ERROR(c.Get(&r.scene_id));
      SCN_RETURN_IF_ERROR(c.Get(&r.object_id));
      SCN_RETURN_IF_ERROR(c.Get(&r.num_asked));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.index));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.kinds));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.poses_B));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.probabilities));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.out_of_volume));
      const size_t m = r.index.size();
      SCN_RETURN_IF_ERROR(CheckItems(
          c, m,
          {r.kinds.size(), r.poses_B.size() / 12, r.probabilities.size(), r.out_of_volume.size()}));
      log->pose_questions.push_back(std::move(r));
      break;
    }
    case RecordType::kConfigQuestion: {
      ConfigQuestion r;
      uint8_t self = 0;
      SCN_RETURN_IF_ERROR(c.Get(&r.question_id));
      SCN_RETURN_IF_ERROR(c.Get(&r.scene_id));
      SCN_RETURN_IF_ERROR(c.Get(&r.held_object_id));
      SCN_RETURN_IF_ERROR(c.GetPose(&r.X_HO));
      SCN_RETURN_IF_ERROR(c.Get(&self));
      r.self_collision = self != 0;
      SCN_RETURN_IF_ERROR(c.Get(&r.num_asked));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.index));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.kinds));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.joints));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.openings));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.probabilities));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.out_of_volume));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.self_collides));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.within_limits));
      const size_t m = r.index.size();
      SCN_RETURN_IF_ERROR(CheckItems(
          c, m,
          {r.kinds.size(), r.joints.size() / 7, r.openings.size(), r.probabilities.size(),
           r.out_of_volume.size(), r.self_collides.size(), r.within_limits.size()}));
      log->config_questions.push_back(std::move(r));
      break;
    }
    case RecordType::kLabels: {
      QuestionLabels r;
      int32_t links = 0;
      SCN_RETURN_IF_ERROR(c.Get(&r.question_id));
      SCN_RETURN_IF_ERROR(c.Get(&links));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.labels));
      SCN_RETURN_IF_ERROR(c.GetArray(&r.link_labels));
      r.num_links = links;
      if (links < 0 || r.link_labels.size() != r.labels.size() * static_cast<size_t>(links))
        return absl::DataLossError(absl::StrCat(where, ": link labels disagree"));
      log->labels.push_back(std::move(r));
      break;
    }
    case RecordType::kSceneNote: {
      SceneNote r;
      uint8_t table = 0, target = 0, has = 0;
      SCN_RETURN_IF_ERROR(c.Get(&r.scene_id));
      SCN_RETURN_IF_ERROR(c.Get(&table));
      SCN_RETURN_IF_ERROR(c.Get(&target));
      SCN_RETURN_IF_ERROR(c.Get(&has));
      for (int i = 0; i < 3; ++i) SCN_RETURN_IF_ERROR(c.Get(&r.target_centroid_B[i]));
      if (target > 2) return absl::DataLossError(absl::StrCat(where, ": bad target flag"));
      r.with_table = table != 0;
      r.target = static_cast<SceneTarget>(target);
      r.has_target = has != 0;
      log->scene_notes.push_back(r);
      break;
    }
    case RecordType::kEvent: {
      EventRecord r;
      SCN_RETURN_IF_ERROR(c.Get(&r.before_question_id));
      SCN_RETURN_IF_ERROR(c.GetString(&r.name));
      log->events.push_back(std::move(r));
      break;
    }
    case RecordType::kModelFrame:
      SCN_RETURN_IF_ERROR(c.GetPose(&log->X_BM));
      log->has_X_BM = true;
      break;
    default:
      // A newer writer's record type: skipped, so readers stay compatible
      // within a version (the CRC already vouched for its bytes).
      return absl::OkStatus();
  }
  return c.Done();
}

}  // namespace

const char* QuestionKindName(QuestionKind kind) {
  switch (kind) {
    case QuestionKind::kOther:
      return "other";
    case QuestionKind::kGripperAtGrasp:
      return "gripper_at_grasp";
    case QuestionKind::kGripperApproach:
      return "gripper_approach";
    case QuestionKind::kArmAtGrasp:
      return "arm_at_grasp";
    case QuestionKind::kMppiRollouts:
      return "mppi_rollouts";
    case QuestionKind::kPlacementObjectPoses:
      return "placement_object_poses";
    case QuestionKind::kPlacementArm:
      return "placement_arm";
  }
  return "unknown";
}

absl::StatusOr<QuestionKind> ParseQuestionKind(const std::string& name) {
  for (int k = 0; k < kNumQuestionKinds; ++k) {
    if (name == QuestionKindName(static_cast<QuestionKind>(k))) return static_cast<QuestionKind>(k);
  }
  return absl::InvalidArgumentError(absl::StrCat("unknown question kind '", name, "'"));
}

std::string EncodeScene(const SceneRecord& r) {
  return EncodeScene(r.scene_id, r.cloud_B.data(), static_cast<int64_t>(r.cloud_B.size() / 3));
}

std::string EncodeScene(uint64_t scene_id, const float* cloud_B, int64_t n) {
  const size_t bytes = static_cast<size_t>(3 * n) * sizeof(float);
  std::string out;
  out.reserve(16 + bytes);
  Put(&out, scene_id);
  Put<uint64_t>(&out, static_cast<uint64_t>(3 * n));
  out.append(reinterpret_cast<const char*>(cloud_B), bytes);
  return out;
}

std::string EncodeObject(const ObjectRecord& r) {
  std::string out;
  Put(&out, r.object_id);
  PutString(&out, r.handle);
  PutArray(&out, r.cloud_O);
  return out;
}

std::string EncodePoseQuestion(const PoseQuestion& r) {
  std::string out;
  Put(&out, r.question_id);
  Put(&out, r.scene_id);
  Put(&out, r.object_id);
  Put(&out, r.num_asked);
  PutArray(&out, r.index);
  PutArray(&out, r.kinds);
  PutArray(&out, r.poses_B);
  PutArray(&out, r.probabilities);
  PutArray(&out, r.out_of_volume);
  return out;
}

std::string EncodeConfigQuestion(const ConfigQuestion& r) {
  std::string out;
  Put(&out, r.question_id);
  Put(&out, r.scene_id);
  Put(&out, r.held_object_id);
  PutPose(&out, r.X_HO);
  Put<uint8_t>(&out, r.self_collision ? 1 : 0);
  Put(&out, r.num_asked);
  PutArray(&out, r.index);
  PutArray(&out, r.kinds);
  PutArray(&out, r.joints);
  PutArray(&out, r.openings);
  PutArray(&out, r.probabilities);
  PutArray(&out, r.out_of_volume);
  PutArray(&out, r.self_collides);
  PutArray(&out, r.within_limits);
  return out;
}

std::string EncodeLabels(const QuestionLabels& r) {
  std::string out;
  Put(&out, r.question_id);
  Put<int32_t>(&out, r.num_links);
  PutArray(&out, r.labels);
  PutArray(&out, r.link_labels);
  return out;
}

std::string EncodeSceneNote(const SceneNote& r) {
  std::string out;
  Put(&out, r.scene_id);
  Put<uint8_t>(&out, r.with_table ? 1 : 0);
  Put<uint8_t>(&out, static_cast<uint8_t>(r.target));
  Put<uint8_t>(&out, r.has_target ? 1 : 0);
  for (int i = 0; i < 3; ++i) Put<double>(&out, r.target_centroid_B[i]);
  return out;
}

std::string EncodeEvent(const EventRecord& r) {
  std::string out;
  Put(&out, r.before_question_id);
  PutString(&out, r.name);
  return out;
}

std::string EncodeModelFrame(const Pose& X_BM) {
  std::string out;
  PutPose(&out, X_BM);
  return out;
}

absl::StatusOr<std::unique_ptr<QueryLogWriter>> QueryLogWriter::Create(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr) return absl::UnavailableError(absl::StrCat("cannot create ", path));
  std::string header(kMagic, sizeof(kMagic));
  Put<uint32_t>(&header, kQueryLogVersion);
  Put<uint32_t>(&header, 0);
  if (std::fwrite(header.data(), 1, header.size(), f) != header.size()) {
    std::fclose(f);
    return absl::UnavailableError(absl::StrCat("cannot write ", path));
  }
  return std::unique_ptr<QueryLogWriter>(new QueryLogWriter(path, f));
}

QueryLogWriter::~QueryLogWriter() { (void)Close(); }

absl::Status QueryLogWriter::Append(RecordType type, const std::string& payload) {
  if (file_ == nullptr) return absl::FailedPreconditionError(absl::StrCat(path_, ": closed"));
  std::string head;
  Put<uint32_t>(&head, static_cast<uint32_t>(type));
  Put<uint64_t>(&head, payload.size());
  uLong crc = crc32_z(0L, reinterpret_cast<const Bytef*>(head.data()), head.size());
  crc = crc32_z(crc, reinterpret_cast<const Bytef*>(payload.data()), payload.size());
  std::string tail;
  Put<uint32_t>(&tail, static_cast<uint32_t>(crc));
  if (std::fwrite(head.data(), 1, head.size(), file_) != head.size() ||
      std::fwrite(payload.data(), 1, payload.size(), file_) != payload.size() ||
      std::fwrite(tail.data(), 1, tail.size(), file_) != tail.size()) {
    return absl::UnavailableError(absl::StrCat("cannot write ", path_));
  }
  return absl::OkStatus();
}

absl::Status QueryLogWriter::Close() {
  if (file_ == nullptr) return absl::OkStatus();
  const bool ok = std::fclose(file_) == 0;
  file_ = nullptr;
  return ok ? absl::OkStatus() : absl::UnavailableError(absl::StrCat("cannot close ", path_));
}

absl::StatusOr<QueryLog> ReadQueryLog(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::NotFoundError(absl::StrCat("cannot open ", path));
  const std::string data((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (data.size() < kHeaderBytes || std::memcmp(data.data(), kMagic, sizeof(kMagic)) != 0)
    return absl::InvalidArgumentError(absl::StrCat(path, ": not a query log"));
  uint32_t version = 0;
  std::memcpy(&version, data.data() + 8, 4);
  if (version != kQueryLogVersion) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": query log version ", version,
                                                   ", this reader knows ", kQueryLogVersion));
  }
  QueryLog log;
  size_t pos = kHeaderBytes;
  while (pos < data.size()) {
    if (data.size() - pos < kFrameBytes) {
      log.truncated = true;
      break;
    }
    uint32_t type = 0;
    uint64_t length = 0;
    std::memcpy(&type, data.data() + pos, 4);
    std::memcpy(&length, data.data() + pos + 4, 8);
    if (length > data.size() - pos - kFrameBytes) {
      log.truncated = true;
      break;
    }
    const char* payload = data.data() + pos + 12;
    uint32_t stored = 0;
    std::memcpy(&stored, payload + length, 4);
    const uLong crc = crc32_z(0L, reinterpret_cast<const Bytef*>(data.data() + pos), 12 + length);
    const std::string where = absl::StrCat(path, " at byte ", pos);
    if (static_cast<uint32_t>(crc) != stored)
      return absl::DataLossError(absl::StrCat(where, ": CRC mismatch"));
    SCN_RETURN_IF_ERROR(
        DecodeRecord(static_cast<RecordType>(type), std::string(payload, length), where, &log));
    pos += kFrameBytes + length;
  }
  return log;
}

}  // namespace scn::planning
