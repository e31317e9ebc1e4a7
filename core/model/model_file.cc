#include "core/model/model_file.h"

#include <fcntl.h>
#include <unistd.h>

#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <set>
#include <unordered_map>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/common/random.h"
#include "core/common/status.h"

namespace scn {
namespace {

#if !defined(__BYTE_ORDER__) || __BYTE_ORDER__ != __ORDER_LITTLE_ENDIAN__
#error "model_file.cc assumes a little-endian host"
#endif

constexpr size_t kHeaderBytes = 40;
constexpr size_t kTrailerBytes = 8;
constexpr size_t kDataAlignment = 64;
constexpr uint32_t kDtypeFloat32 = 1;
constexpr size_t kMaxRank = 8;
constexpr size_t kMaxNameBytes = 1024;

struct CrcTable {
  uint32_t t[8][256];
  CrcTable() {
    for (uint32_t i = 0; i < 256; ++i) {
      uint32_t c = i;
      for (int k = 0; k < 8; ++k) c = (c & 1) ? 0xEDB88320u ^ (c >> 1) : c >> 1;
      t[0][i] = c;
    }
    for (uint32_t i = 0; i < 256; ++i) {
      for (int s = 1; s < 8; ++s) t[s][i] = (t[s - 1][i] >> 8) ^ t[0][t[s - 1][i] & 0xFF];
    }
  }
};

const CrcTable& Table() {
  static const CrcTable table;
  return table;
}

// Little-endian appends and reads.
template <typename T>
void Put(std::string* out, T v) {
  char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  out->append(b, sizeof(T));
}

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& source) : bytes_(bytes), source_(source) {}

  template <typename T>
  absl::StatusOr<T> Get(size_t* pos, const char* what) const {
    if (*pos + sizeof(T) > bytes_.size()) return Truncated(what);
    T v;
    std::memcpy(&v, bytes_.data() + *pos, sizeof(T));
    *pos += sizeof(T);
    return v;
  }
  absl::StatusOr<std::string> GetBytes(size_t* pos, size_t n, const char* what) const {
    if (n > bytes_.size() || *pos > bytes_.size() - n) return Truncated(what);
    std::string s = bytes_.substr(*pos, n);
    *pos += n;
    return s;
  }
  absl::Status Truncated(const char* what) const {
    return absl::InvalidArgumentError(absl::StrCat(
        source_, ": truncated model file (", bytes_.size(), " bytes; ended inside ", what, ")"));
  }
  absl::Status Corrupt(const std::string& what) const {
    return absl::InvalidArgumentError(absl::StrCat(source_, ": corrupted model file: ", what));
  }

 private:
  const std::string& bytes_;
  const std::string& source_;
};

size_t AlignUp(size_t n) { return (n + kDataAlignment - 1) / kDataAlignment * kDataAlignment; }

std::string ShapeString(const std::vector<int64_t>& shape) {
  return absl::StrCat("[", absl::StrJoin(shape, ", "), "]");
}

}  // namespace

int64_t NamedTensor::numel() const {
  int64_t n = 1;
  for (int64_t d : shape) n *= d;
  return n;
}

const NamedTensor* ModelFile::Find(const std::string& name) const {
  for (const auto& t : tensors) {
    if (t.name == name) return &t;
  }
  return nullptr;
}

uint32_t Crc32(const void* data, size_t size, uint32_t crc) {
  const auto& t = Table().t;
  const auto* p = static_cast<const uint8_t*>(data);
  crc = ~crc;
  while (size >= 8) {
    uint32_t lo, hi;
    std::memcpy(&lo, p, 4);
    std::memcpy(&hi, p + 4, 4);
    lo ^= crc;
    crc = t[7][lo & 0xFF] ^ t[6][(lo >> 8) & 0xFF] ^ t[5][(lo >> 16) & 0xFF] ^ t[4][lo >> 24] ^
          t[3][hi & 0xFF] ^ t[2][(hi >> 8) & 0xFF] ^ t[1][(hi >> 16) & 0xFF] ^ t[0][hi >> 24];
    p += 8;
    size -= 8;
  }
  while (size-- > 0) crc = t[0][(crc ^ *p++) & 0xFF] ^ (crc >> 8);
  return ~crc;
}

std::string SerializeModelFile(const ModelFile& file) {
  // Directory first (it fixes the data offsets), then assemble.
  const size_t meta_end = kHeaderBytes + file.metadata_json.size() + 4;
  size_t dir_bytes = 0;
  for (const auto& t : file.tensors) {
    dir_bytes += 4 + t.name.size() + 4 + 4 + 8 * t.shape.size() + 8 + 8 + 4;
  }
  size_t offset = AlignUp(meta_end + dir_bytes + 4);
  std::string dir;
  dir.reserve(dir_bytes);
  std::vector<size_t> offsets;
  for (const auto& t : file.tensors) {
    SCN_CHECK(static_cast<int64_t>(t.data.size()) == t.numel());
    Put<uint32_t>(&dir, static_cast<uint32_t>(t.name.size()));
    dir.append(t.name);
    Put<uint32_t>(&dir, kDtypeFloat32);
    Put<uint32_t>(&dir, static_cast<uint32_t>(t.shape.size()));
    for (int64_t d : t.shape) Put<uint64_t>(&dir, static_cast<uint64_t>(d));
    const size_t nbytes = t.data.size() * sizeof(float);
    Put<uint64_t>(&dir, offset);
    Put<uint64_t>(&dir, nbytes);
    Put<uint32_t>(&dir, Crc32(t.data.data(), nbytes));
    offsets.push_back(offset);
    offset = AlignUp(offset + nbytes);
  }
  SCN_CHECK(dir.size() == dir_bytes);
  const size_t total = offset + kTrailerBytes;

  std::string out;
  out.reserve(total);
  out.append(kModelFileMagic, 8);
  Put<uint32_t>(&out, kModelFormatVersion);
  Put<uint32_t>(&out, static_cast<uint32_t>(file.tensors.size()));
  Put<uint64_t>(&out, total);
  Put<uint64_t>(&out, file.metadata_json.size());
  Put<uint32_t>(&out, 0);  // flags
  Put<uint32_t>(&out, Crc32(out.data(), out.size()));
  out.append(file.metadata_json);
  Put<uint32_t>(&out, Crc32(file.metadata_json.data(), file.metadata_json.size()));
  out.append(dir);
  Put<uint32_t>(&out, Crc32(dir.data(), dir.size()));
  for (size_t i = 0; i < file.tensors.size(); ++i) {
    out.resize(offsets[i], '\0');
    const auto& d = file.tensors[i].data;
    out.append(reinterpret_cast<const char*>(d.data()), d.size() * sizeof(float));
  }
  out.resize(total - kTrailerBytes, '\0');
  out.append(kModelFileEndMagic, 8);
  SCN_CHECK(out.size() == total);
  return out;
}

absl::StatusOr<ModelFile> ParseModelFile(const std::string& bytes, const std::string& source) {
  Reader r(bytes, source);
  if (bytes.size() < 8 || std::memcmp(bytes.data(), kModelFileMagic, 8) != 0) {
    if (bytes.size() < 8 && std::memcmp(bytes.data(), kModelFileMagic, bytes.size()) == 0) {
      return r.Truncated("the header");
    }
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": not a SceneCollisionNet model file (bad magic)"));
  }
  if (bytes.size() < kHeaderBytes) return r.Truncated("the header");
  size_t pos = 8;
  SCN_ASSIGN_OR_RETURN(const uint32_t version, r.Get<uint32_t>(&pos, "the header"));
  SCN_ASSIGN_OR_RETURN(const uint32_t num_tensors, r.Get<uint32_t>(&pos, "the header"));
  SCN_ASSIGN_OR_RETURN(const uint64_t total, r.Get<uint64_t>(&pos, "the header"));
  SCN_ASSIGN_OR_RETURN(const uint64_t meta_bytes, r.Get<uint64_t>(&pos, "the header"));
  SCN_ASSIGN_OR_RETURN(const uint32_t flags, r.Get<uint32_t>(&pos, "the header"));
  SCN_ASSIGN_OR_RETURN(const uint32_t header_crc, r.Get<uint32_t>(&pos, "the header"));
  if (Crc32(bytes.data(), kHeaderBytes - 4) != header_crc) return r.Corrupt("header CRC mismatch");
  if (version != kModelFormatVersion) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": unsupported model format version ",
                                                   version, " (this build reads ",
                                                   kModelFormatVersion, ")"));
  }
  (void)flags;
  if (bytes.size() < total) {
    return absl::InvalidArgumentError(
        absl::StrCat(source, ": truncated model file (", bytes.size(), " of ", total, " bytes)"));
  }
  if (bytes.size() > total) {
    return r.Corrupt(absl::StrCat(bytes.size() - total, " unexpected bytes after the end"));
  }
  if (std::memcmp(bytes.data() + total - kTrailerBytes, kModelFileEndMagic, 8) != 0) {
    return r.Corrupt("end marker missing");
  }

  ModelFile file;
  SCN_ASSIGN_OR_RETURN(file.metadata_json, r.GetBytes(&pos, meta_bytes, "the metadata"));
  SCN_ASSIGN_OR_RETURN(const uint32_t meta_crc, r.Get<uint32_t>(&pos, "the metadata"));
  if (Crc32(file.metadata_json.data(), file.metadata_json.size()) != meta_crc) {
    return r.Corrupt("metadata CRC mismatch");
  }

  struct Entry {
    uint64_t offset, nbytes;
    uint32_t crc;
  };
  std::vector<Entry> entries;
  std::set<std::string> names;
  const size_t dir_start = pos;
  for (uint32_t i = 0; i < num_tensors; ++i) {
    NamedTensor t;
    SCN_ASSIGN_OR_RETURN(const uint32_t name_len, r.Get<uint32_t>(&pos, "the tensor directory"));
    if (name_len == 0 || name_len > kMaxNameBytes) {
      return r.Corrupt(absl::StrCat("tensor ", i, " has a bad name length ", name_len));
    }
    SCN_ASSIGN_OR_RETURN(t.name, r.GetBytes(&pos, name_len, "the tensor directory"));
    SCN_ASSIGN_OR_RETURN(const uint32_t dtype, r.Get<uint32_t>(&pos, "the tensor directory"));
    SCN_ASSIGN_OR_RETURN(const uint32_t rank, r.Get<uint32_t>(&pos, "the tensor directory"));
    if (dtype != kDtypeFloat32) {
      return r.Corrupt(absl::StrCat("tensor '", t.name, "' has unknown dtype ", dtype));
    }
    if (rank > kMaxRank) {
      return r.Corrupt(absl::StrCat("tensor '", t.name, "' has rank ", rank));
    }
    uint64_t numel = 1;
    for (uint32_t k = 0; k < rank; ++k) {
      SCN_ASSIGN_OR_RETURN(const uint64_t d, r.Get<uint64_t>(&pos, "the tensor directory"));
      if (d > (uint64_t{1} << 32)) return r.Corrupt("tensor dimension out of range");
      numel *= d;
      if (numel > total) return r.Corrupt(absl::StrCat("tensor '", t.name, "' is too large"));
      t.shape.push_back(static_cast<int64_t>(d));
    }
    Entry e;
    SCN_ASSIGN_OR_RETURN(e.offset, r.Get<uint64_t>(&pos, "the tensor directory"));
    SCN_ASSIGN_OR_RETURN(e.nbytes, r.Get<uint64_t>(&pos, "the tensor directory"));
    SCN_ASSIGN_OR_RETURN(e.crc, r.Get<uint32_t>(&pos, "the tensor directory"));
    if (e.nbytes != numel * sizeof(float)) {
      return r.Corrupt(absl::StrCat("tensor '", t.name, "' byte count ", e.nbytes,
                                    " does not match its shape ", ShapeString(t.shape)));
    }
    if (e.offset > total - kTrailerBytes || e.nbytes > total - kTrailerBytes - e.offset) {
      return r.Corrupt(absl::StrCat("tensor '", t.name, "' lies outside the file"));
    }
    if (!names.insert(t.name).second) {
      return r.Corrupt(absl::StrCat("duplicate tensor '", t.name, "'"));
    }
    file.tensors.push_back(std::move(t));
    entries.push_back(e);
  }
  SCN_ASSIGN_OR_RETURN(const uint32_t dir_crc, r.Get<uint32_t>(&pos, "the tensor directory"));
  if (Crc32(bytes.data() + dir_start, pos - 4 - dir_start) != dir_crc) {
    return r.Corrupt("tensor directory CRC mismatch");
  }
  for (size_t i = 0; i < entries.size(); ++i) {
    const Entry& e = entries[i];
    if (e.offset < pos) {
      return r.Corrupt(absl::StrCat("tensor '", file.tensors[i].name, "' overlaps the directory"));
    }
    const char* p = bytes.data() + e.offset;
    if (Crc32(p, e.nbytes) != e.crc) {
      return r.Corrupt(absl::StrCat("CRC mismatch in tensor '", file.tensors[i].name, "'"));
    }
    auto& data = file.tensors[i].data;
    data.resize(e.nbytes / sizeof(float));
    if (e.nbytes > 0) std::memcpy(data.data(), p, e.nbytes);  // data() may be null when empty
  }
  return file;
}

absl::Status WriteModelFile(const std::string& path, const ModelFile& file) {
  namespace fs = std::filesystem;
  const std::string bytes = SerializeModelFile(file);
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  const std::string tmp = path + ".tmp." + std::to_string(::getpid());
  const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_TRUNC | O_CLOEXEC, 0644);
  if (fd < 0) {
    return absl::PermissionDeniedError(
        absl::StrCat("cannot create ", tmp, ": ", std::strerror(errno)));
  }
  size_t done = 0;
  while (done < bytes.size()) {
    const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
    if (n < 0) {
      if (errno == EINTR) continue;
      const int err = errno;
      ::close(fd);
      ::unlink(tmp.c_str());
      return absl::ResourceExhaustedError(
          absl::StrCat("writing ", tmp, " failed: ", std::strerror(err)));
    }
    done += static_cast<size_t>(n);
  }
  if (::fsync(fd) != 0 || ::close(fd) != 0) {
    ::unlink(tmp.c_str());
    return absl::ResourceExhaustedError(absl::StrCat("flushing ", tmp, " failed"));
  }
  if (::rename(tmp.c_str(), path.c_str()) != 0) {
    const int err = errno;
    ::unlink(tmp.c_str());
    return absl::PermissionDeniedError(
        absl::StrCat("renaming ", tmp, " to ", path, " failed: ", std::strerror(err)));
  }
  return absl::OkStatus();
}

absl::StatusOr<ModelFile> ReadModelFile(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec))
    return absl::NotFoundError(absl::StrCat("model file not found: ", path));
  if (fs::is_directory(path, ec)) {
    return absl::InvalidArgumentError(absl::StrCat(path, " is a directory, not a model file"));
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) return absl::PermissionDeniedError(absl::StrCat("cannot open ", path));
  std::string bytes;
  in.seekg(0, std::ios::end);
  const std::streamoff size = in.tellg();
  in.seekg(0, std::ios::beg);
  bytes.resize(static_cast<size_t>(std::max<std::streamoff>(size, 0)));
  if (size > 0 && !in.read(bytes.data(), size)) {
    return absl::DataLossError(absl::StrCat("reading ", path, " failed"));
  }
  return ParseModelFile(bytes, path);
}

absl::Status ValidateModelTensors(const ModelFile& file, const ModelConfig& config,
                                  const std::string& prefix, bool allow_extra) {
  std::unordered_map<std::string, const NamedTensor*> by_name;
  for (const auto& t : file.tensors) by_name[t.name] = &t;
  size_t matched = 0;
  for (const auto& spec : ExpectedTensors(config)) {
    const std::string name = prefix + spec.name;
    auto it = by_name.find(name);
    if (it == by_name.end()) {
      return absl::InvalidArgumentError(
          absl::StrCat("model file lacks tensor '", name, "' that its config requires"));
    }
    const NamedTensor& t = *it->second;
    if (t.shape != spec.shape) {
      return absl::InvalidArgumentError(absl::StrCat("tensor '", name, "' has shape ",
                                                     ShapeString(t.shape), ", config needs ",
                                                     ShapeString(spec.shape)));
    }
    for (float v : t.data) {
      if (!std::isfinite(v)) {
        return absl::InvalidArgumentError(
            absl::StrCat("tensor '", name, "' has non-finite values"));
      }
    }
    ++matched;
  }
  if (!allow_extra) {
    for (const auto& t : file.tensors) {
      if (t.name.compare(0, prefix.size(), prefix) != 0) continue;
      bool known = false;
      for (const auto& spec : ExpectedTensors(config)) known |= (prefix + spec.name == t.name);
      if (!known) {
        return absl::InvalidArgumentError(
            absl::StrCat("model file has tensor '", t.name, "' that its config does not define"));
      }
    }
  }
  (void)matched;
  return absl::OkStatus();
}

absl::StatusOr<LoadedModel> LoadModelFromFile(ModelFile file, const std::string& source) {
  LoadedModel m;
  std::string config_json;
  try {
    const auto meta = nlohmann::json::parse(file.metadata_json);
    if (!meta.is_object() || !meta.contains("config")) {
      return absl::InvalidArgumentError(absl::StrCat(source, ": metadata has no \"config\""));
    }
    config_json = meta.at("config").dump();
  } catch (const std::exception& e) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": bad metadata JSON: ", e.what()));
  }
  auto config = ModelConfigFromJson(config_json);
  if (!config.ok()) {
    return absl::InvalidArgumentError(absl::StrCat(source, ": ", config.status().message()));
  }
  m.config = *std::move(config);
  absl::Status st = ValidateModelTensors(file, m.config);
  if (!st.ok()) return absl::InvalidArgumentError(absl::StrCat(source, ": ", st.message()));
  m.file = std::move(file);
  return m;
}

absl::StatusOr<LoadedModel> LoadModel(const std::string& path) {
  SCN_ASSIGN_OR_RETURN(ModelFile file, ReadModelFile(path));
  return LoadModelFromFile(std::move(file), path);
}

std::string BuildModelMetadata(const ModelConfig& config, const std::string& training_json) {
  using Json = nlohmann::ordered_json;
  Json j;
  j["format"] = "scenecollisionnet-model";
  j["format_version"] = kModelFormatVersion;
  j["config"] = Json::parse(ModelConfigToJson(config));
  const auto fine = config.GridDims();
  const auto coarse = config.CoarseGridDims();
  j["scene_volume"] = {
      {"lower", {config.volume_lower.x(), config.volume_lower.y(), config.volume_lower.z()}},
      {"upper", {config.volume_upper.x(), config.volume_upper.y(), config.volume_upper.z()}},
      {"voxel_size", {config.voxel_size.x(), config.voxel_size.y(), config.voxel_size.z()}},
      {"fine_grid", {fine[0], fine[1], fine[2]}},
      {"coarse_grid", {coarse[0], coarse[1], coarse[2]}},
      {"voxel_order", "x-major: (i0 * n1 + i1) * n2 + i2"}};
  j["model_frame"] = {
      {"X_MW", j["config"]["X_MW"]},
      {"convention",
       "p_M = X_MW * p_W; M: table top at z = 0, table centre at the origin, metres. Scene "
       "clouds in M, object clouds in their centroid frame Q, query poses X_MQ as "
       "[tx ty tz qw qx qy qz]."}};
  j["default_threshold"] = config.default_threshold;
  j["decision"] = "collision iff sigmoid(logit) > threshold; out-of-volume poses are not scored";
  j["layout"] = {
      {"linear", "weight [out, in], bias [out]; y = W x + b"},
      {"conv3d", "weight [out, in, 3, 3, 3], stride 1, padding 1"},
      {"deconv3d", "ConvTranspose3d weight [in, out, 2, 2, 2], stride 2"},
      {"sa_input", "SA2/SA3 inputs are [xyz (3), features]; SA3 xyz are the SA2 centroids"},
      {"classifier_input",
       "classifier.fc.0 columns: [object feature, coarse voxel feature (A then B), offset xyz, "
       "R00 R10 R20 R01 R11 R21]"},
      {"activation", "ReLU after every layer except the deconvolution and the final logit"}};
  Json training = Json::object();
  try {
    training = Json::parse(training_json.empty() ? "{}" : training_json);
  } catch (const std::exception&) {
    training = Json{{"raw", training_json}};
  }
  j["training"] = training;
  return j.dump(2);
}

ModelFile RandomModelFile(const ModelConfig& config, uint64_t seed) {
  ModelFile file;
  file.metadata_json = BuildModelMetadata(config, "{\"source\": \"RandomModelFile\"}");
  Rng rng(seed);
  for (const auto& spec : ExpectedTensors(config)) {
    NamedTensor t;
    t.name = spec.name;
    t.shape = spec.shape;
    int64_t fan_in = 1;
    for (size_t k = 1; k < spec.shape.size(); ++k) fan_in *= spec.shape[k];
    if (spec.shape.size() == 1) fan_in = spec.shape[0];
    const double bound = 1.0 / std::sqrt(static_cast<double>(std::max<int64_t>(fan_in, 1)));
    t.data.resize(t.numel());
    for (float& v : t.data) v = static_cast<float>(rng.Uniform(-bound, bound));
    file.tensors.push_back(std::move(t));
  }
  return file;
}

}  // namespace scn
