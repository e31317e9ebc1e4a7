#include "core/model/model_file.h"

#include <cmath>
#include <cstring>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <set>
#include <unordered_map>

#include <zlib.h>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_join.h"
#include "core/common/byte_order.h"
#include "core/common/file_io.h"
#include "core/common/random.h"
#include "core/common/status.h"

namespace scn {
namespace {

// Scalars and float16 values go through the little-endian codec; float32
// tensors are copied as they are in memory, the same bytes on such a host.
static_assert(kHostLittleEndian, "model_file.cc copies float32 tensors in host byte order");

constexpr size_t kHeaderBytes = 40;
constexpr size_t kTrailerBytes = 8;
constexpr size_t kDataAlignment = 64;
constexpr uint32_t kDtypeFloat32 = 1;
constexpr uint32_t kDtypeFloat16 = 2;
constexpr size_t kMaxRank = 8;
constexpr size_t kMaxNameBytes = 1024;

template <typename T>
void Put(std::string* out, T v) {
  AppendLittleEndian(out, v);
}

class Reader {
 public:
  Reader(const std::string& bytes, const std::string& source) : bytes_(bytes), source_(source) {}

  template <typename T>
  absl::StatusOr<T> Get(size_t* pos, const char* what) const {
    if (*pos + sizeof(T) > bytes_.size()) return Truncated(what);
    const T v = LoadLittleEndian<T>(bytes_.data() + *pos);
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
  return static_cast<uint32_t>(
      crc32_z(crc, static_cast<const Bytef*>(data), static_cast<z_size_t>(size)));
}

uint32_t ModelFingerprint(const ModelFile& file) {
  uint32_t crc = Crc32(file.metadata_json.data(), file.metadata_json.size());
  for (const auto& t : file.tensors) {
    crc = Crc32(t.name.data(), t.name.size(), crc);
    crc = Crc32(t.data.data(), t.data.size() * sizeof(float), crc);
  }
  return crc;
}

absl::StatusOr<TensorStorage> TensorStorageFromName(const std::string& name) {
  if (name == "float32") return TensorStorage::kFloat32;
  if (name == "float16") return TensorStorage::kFloat16;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown tensor storage '", name, "' (expected float32 or float16)"));
}

uint16_t FloatToHalf(float value) {
  uint32_t f;
  std::memcpy(&f, &value, 4);
  const uint32_t sign = (f >> 16) & 0x8000u;
  const uint32_t abs = f & 0x7FFFFFFFu;
  if (abs >= 0x7F800000u) {  // inf or NaN (NaN keeps a quiet payload bit)
    return static_cast<uint16_t>(sign | 0x7C00u | (abs > 0x7F800000u ? 0x200u : 0u));
  }
  if (abs >= 0x477FF000u) return static_cast<uint16_t>(sign | 0x7C00u);  // rounds past 65504
  if (abs < 0x38800000u) {  // float16 subnormal or zero: scale by 2^24, round half even
    if (abs < 0x33000000u) return static_cast<uint16_t>(sign);  // below half the least subnormal
    const uint32_t mantissa = (abs & 0x7FFFFFu) | 0x800000u;
    const int shift = 126 - static_cast<int>(abs >> 23);  // 14 + (113 - exponent) - 1
    uint32_t h = mantissa >> shift;
    const uint32_t rest = mantissa & ((1u << shift) - 1);
    const uint32_t halfway = 1u << (shift - 1);
    if (rest > halfway || (rest == halfway && (h & 1u))) ++h;
    return static_cast<uint16_t>(sign | h);
  }
  // Normal: rebias the exponent (127 -> 15) and round the 13 dropped bits.
  uint32_t h = ((abs >> 13) - (112u << 10));
  const uint32_t rest = abs & 0x1FFFu;
  if (rest > 0x1000u || (rest == 0x1000u && (h & 1u))) ++h;
  return static_cast<uint16_t>(sign | h);
}

float HalfToFloat(uint16_t half) {
  const uint32_t sign = static_cast<uint32_t>(half & 0x8000u) << 16;
  const uint32_t exponent = (half >> 10) & 0x1Fu;
  uint32_t mantissa = half & 0x3FFu;
  uint32_t f;
  if (exponent == 0) {
    if (mantissa == 0) {
      f = sign;
    } else {  // subnormal: normalise
      int e = -1;
      do {
        ++e;
        mantissa <<= 1;
      } while ((mantissa & 0x400u) == 0);
      f = sign | ((112u - e) << 23) | ((mantissa & 0x3FFu) << 13);
    }
  } else if (exponent == 0x1F) {
    f = sign | 0x7F800000u | (mantissa << 13);
  } else {
    f = sign | ((exponent + 112u) << 23) | (mantissa << 13);
  }
  float out;
  std::memcpy(&out, &f, 4);
  return out;
}

std::string SerializeModelFile(const ModelFile& file) {
  // Directory first (it fixes the data offsets), then assemble.
  const size_t meta_end = kHeaderBytes + file.metadata_json.size() + 4;
  size_t dir_bytes = 0;
  for (const auto& t : file.tensors) {
    dir_bytes += 4 + t.name.size() + 4 + 4 + 8 * t.shape.size() + 8 + 8 + 4;
  }
  const bool half = file.storage == TensorStorage::kFloat16;
  const size_t value_bytes = half ? 2 : sizeof(float);
  // Each tensor's bytes as stored (float16 converted once, reused for the CRC).
  std::vector<std::string> halves(half ? file.tensors.size() : 0);
  for (size_t i = 0; i < halves.size(); ++i) {
    const auto& d = file.tensors[i].data;
    halves[i].resize(d.size() * 2);
    for (size_t k = 0; k < d.size(); ++k) StoreLittleEndian(&halves[i][2 * k], FloatToHalf(d[k]));
  }
  auto blob = [&](size_t i) -> std::pair<const char*, size_t> {
    if (half) return {halves[i].data(), halves[i].size()};
    const auto& d = file.tensors[i].data;
    return {reinterpret_cast<const char*>(d.data()), d.size() * sizeof(float)};
  };
  size_t offset = AlignUp(meta_end + dir_bytes + 4);
  std::string dir;
  dir.reserve(dir_bytes);
  std::vector<size_t> offsets;
  for (size_t i = 0; i < file.tensors.size(); ++i) {
    const NamedTensor& t = file.tensors[i];
    SCN_CHECK(static_cast<int64_t>(t.data.size()) == t.numel());
    Put<uint32_t>(&dir, static_cast<uint32_t>(t.name.size()));
    dir.append(t.name);
    Put<uint32_t>(&dir, half ? kDtypeFloat16 : kDtypeFloat32);
    Put<uint32_t>(&dir, static_cast<uint32_t>(t.shape.size()));
    for (int64_t d : t.shape) Put<uint64_t>(&dir, static_cast<uint64_t>(d));
    const auto [bytes, nbytes] = blob(i);
    SCN_CHECK(nbytes == t.data.size() * value_bytes);
    Put<uint64_t>(&dir, offset);
    Put<uint64_t>(&dir, nbytes);
    Put<uint32_t>(&dir, Crc32(bytes, nbytes));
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
    const auto [bytes, nbytes] = blob(i);
    out.append(bytes, nbytes);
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
    uint32_t crc, dtype;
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
    if (dtype != kDtypeFloat32 && dtype != kDtypeFloat16) {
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
    e.dtype = dtype;
    SCN_ASSIGN_OR_RETURN(e.offset, r.Get<uint64_t>(&pos, "the tensor directory"));
    SCN_ASSIGN_OR_RETURN(e.nbytes, r.Get<uint64_t>(&pos, "the tensor directory"));
    SCN_ASSIGN_OR_RETURN(e.crc, r.Get<uint32_t>(&pos, "the tensor directory"));
    if (e.nbytes != numel * (dtype == kDtypeFloat16 ? 2 : sizeof(float))) {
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
    if (e.dtype == kDtypeFloat16) {
      file.storage = TensorStorage::kFloat16;
      data.resize(e.nbytes / 2);
      for (size_t k = 0; k < data.size(); ++k)
        data[k] = HalfToFloat(LoadLittleEndian<uint16_t>(p + 2 * k));
    } else {
      data.resize(e.nbytes / sizeof(float));
      if (e.nbytes > 0) std::memcpy(data.data(), p, e.nbytes);  // data() may be null when empty
    }
  }
  return file;
}

absl::Status WriteModelFile(const std::string& path, const ModelFile& file) {
  namespace fs = std::filesystem;
  if (file.storage == TensorStorage::kFloat16) {
    for (const auto& t : file.tensors) {
      for (float v : t.data) {
        if (!(std::abs(v) <= 65504.0f))
          return absl::InvalidArgumentError(absl::StrCat(
              path, ": tensor '", t.name, "' holds ", v, ", outside the float16 range"));
      }
    }
  }
  const std::string bytes = SerializeModelFile(file);
  const fs::path target(path);
  std::error_code ec;
  if (target.has_parent_path()) fs::create_directories(target.parent_path(), ec);
  return WriteFileAtomic(path, bytes);
}

absl::StatusOr<ModelFile> ReadModelFile(const std::string& path) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (!fs::exists(path, ec))
    return absl::NotFoundError(absl::StrCat("model file not found: ", path));
  if (fs::is_directory(path, ec)) {
    return absl::InvalidArgumentError(absl::StrCat(path, " is a directory, not a model file"));
  }
  SCN_ASSIGN_OR_RETURN(const std::string bytes, ReadFile(path));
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
