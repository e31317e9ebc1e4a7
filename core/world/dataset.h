// Dataset shards: compact, versioned files of PairSamples. Format in
// docs/dataset_format.md. A dataset is a directory with `dataset.json`
// (generation parameters) and shard-NNNNN.scnd files.
#pragma once

#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/world/pair.h"
#include "core/world/pair_generator.h"

namespace scn {

constexpr uint32_t kShardFormatVersion = 1;

// Serialises one pair into a record (uncompressed) and back. Clouds are
// quantised to int16 over their bounding box (step < 0.03 mm for the scene
// volume); poses, meshes and labels are stored exactly.
std::string EncodePair(const PairSample& pair);
absl::StatusOr<PairSample> DecodePair(const std::string& record, const std::string& where);

// Writes pairs to one shard file (atomically: temp file then rename).
class ShardWriter {
 public:
  explicit ShardWriter(std::string path, int zstd_level = 3);
  void Add(const PairSample& pair);
  absl::Status Close();
  size_t num_pairs() const { return offsets_.size(); }

 private:
  std::string path_;
  int level_;
  std::string body_;
  std::vector<uint64_t> offsets_;
};

// Reads a shard; validates the header, index and footer on open.
class ShardReader {
 public:
  static absl::StatusOr<std::unique_ptr<ShardReader>> Open(const std::string& path);
  size_t num_pairs() const { return offsets_.empty() ? 0 : offsets_.size() - 1; }
  absl::StatusOr<PairSample> Read(size_t i) const;

 private:
  std::string path_;
  std::string data_;
  std::vector<uint64_t> offsets_;  // record start offsets, plus the end
};

struct GenerateOptions {
  std::string out_dir;
  int64_t num_pairs = 100;
  int pairs_per_shard = 256;
  int threads = 2;
  uint64_t seed = 1;
  bool progress = true;
  int zstd_level = 3;
};

// Generates a dataset; resumable: complete shards that match the manifest
// are kept, the rest regenerated. Byte-identical output for a given seed
// and parameters, whatever the thread count.
absl::Status GenerateDataset(const PairGenerator& generator, const GenerateOptions& options,
                             const std::string& generator_json);

struct DatasetInfo {
  std::string dir;
  std::vector<std::string> shards;
  std::vector<size_t> shard_sizes;
  int64_t num_pairs = 0;
  std::string manifest_json;
};
absl::StatusOr<DatasetInfo> ScanDataset(const std::string& dir);

// A finite PairSource over a dataset directory (or a single shard file),
// in pair order; `max_pairs` < 0 means all.
absl::StatusOr<std::unique_ptr<PairSource>> OpenDataset(const std::string& path,
                                                        int64_t max_pairs = -1);

}  // namespace scn
