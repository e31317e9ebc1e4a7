// The SceneCollisionNet model file: JSON metadata plus named float32
// tensors, readable without libtorch (the serving engine uses plain C++ and
// Eigen). The byte layout is documented in docs/model_format.md. Training
// checkpoints use the same container with "model/" and "momentum/" tensor
// name prefixes.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/model/model_config.h"

namespace scn {

constexpr char kModelFileMagic[9] = "SCNMODEL";
constexpr char kModelFileEndMagic[9] = "SCNMEND1";
constexpr uint32_t kModelFormatVersion = 1;

// How tensors are stored on disk; in memory they are always float32.
// kFloat16: IEEE binary16, rounded to nearest even (half the size; the
// compute stays float32). Checkpoints keep kFloat32 for exact resume.
enum class TensorStorage { kFloat32, kFloat16 };
// "float32" / "float16"; InvalidArgument for anything else.
absl::StatusOr<TensorStorage> TensorStorageFromName(const std::string& name);

// A dense float32 tensor, row-major (C order) in `shape`.
struct NamedTensor {
  std::string name;
  std::vector<int64_t> shape;
  std::vector<float> data;  // product(shape) values

  int64_t numel() const;
};

struct ModelFile {
  std::string metadata_json;  // a JSON object (see docs/model_format.md)
  std::vector<NamedTensor> tensors;
  // On-disk storage: set by ParseModelFile from the file (float16 when any
  // tensor is), used by SerializeModelFile.
  TensorStorage storage = TensorStorage::kFloat32;

  const NamedTensor* Find(const std::string& name) const;  // nullptr if absent
};

// CRC-32 (IEEE 802.3, the zlib / PNG polynomial; zlib's crc32()); `crc`
// chains calls.
uint32_t Crc32(const void* data, size_t size, uint32_t crc = 0);
// CRC-32 over a model's metadata and weights (names and float32 values):
// what a checker's encodings carry, so that encodings of one model are
// accepted only by checkers on the same weights.
uint32_t ModelFingerprint(const ModelFile& file);

// Encodes / decodes the container. Decode errors are InvalidArgument and say
// what is wrong (truncated, bad magic, CRC mismatch in which part, ...);
// `source` names the file in messages.
std::string SerializeModelFile(const ModelFile& file);
absl::StatusOr<ModelFile> ParseModelFile(const std::string& bytes,
                                         const std::string& source = "model file");

// IEEE binary16 conversions (round to nearest even; values beyond the
// float16 range become infinity).
uint16_t FloatToHalf(float value);
float HalfToFloat(uint16_t half);

// Writes atomically (temporary file in the same directory, fsync, rename).
// With kFloat16 storage, InvalidArgument when a value is not finite in
// float16 (|v| > 65504).
absl::Status WriteModelFile(const std::string& path, const ModelFile& file);
// NotFound if the file does not exist; InvalidArgument if it is not a valid
// model file.
absl::StatusOr<ModelFile> ReadModelFile(const std::string& path);

// Checks that `file` holds exactly the tensors ExpectedTensors(config) lists
// (names prefixed by `prefix`), with matching shapes and finite values.
// Other tensors are allowed only when `allow_extra` is set.
absl::Status ValidateModelTensors(const ModelFile& file, const ModelConfig& config,
                                  const std::string& prefix = "", bool allow_extra = false);

// A model file read, its config parsed from metadata["config"] and its
// tensors validated against that config.
struct LoadedModel {
  ModelConfig config;
  ModelFile file;
};
absl::StatusOr<LoadedModel> LoadModel(const std::string& path);
absl::StatusOr<LoadedModel> LoadModelFromFile(ModelFile file, const std::string& source);

// The metadata JSON object a model file carries: format, config, scene
// volume and grids, model-frame convention, default threshold, tensor layout
// notes, and `training_json` (a JSON object, provenance) under "training".
std::string BuildModelMetadata(const ModelConfig& config, const std::string& training_json);

// A complete, valid model file with uniform(-1/sqrt(fan_in), 1/sqrt(fan_in))
// weights, for tests of readers that do not link libtorch.
ModelFile RandomModelFile(const ModelConfig& config, uint64_t seed);

}  // namespace scn
