#include "core/world/dataset.h"

#include <zstd.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <nlohmann/json.hpp>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/byte_order.h"
#include "core/common/file_io.h"
#include "core/common/parallel_for.h"
#include "core/common/progress.h"
#include "core/common/status.h"

namespace scn {
namespace fs = std::filesystem;
namespace {

constexpr char kShardMagic[8] = {'S', 'C', 'N', 'S', 'H', 'R', 'D', '1'};
constexpr char kFooterMagic[8] = {'S', 'C', 'N', 'S', 'E', 'N', 'D', '1'};
constexpr uint32_t kRecordMagic = 0x52504353;  // "SCPR"
constexpr size_t kHeaderSize = 16;             // magic, version, reserved
constexpr size_t kFooterSize = 24;             // index offset, count, magic

// Scalars go through the little-endian codec. Arrays (poses, vertices,
// faces, voxel codes) are copied as they are in memory, which is the same
// little-endian layout on the hosts the project targets.
static_assert(kHostLittleEndian, "dataset shards copy arrays in host byte order");

class ByteWriter {
 public:
  template <typename T>
  void Put(T v) {
    AppendLittleEndian(&out_, v);
  }
  void PutBytes(const void* p, size_t n) { out_.append(static_cast<const char*>(p), n); }
  void PutString(const std::string& s) {
    Put<uint32_t>(static_cast<uint32_t>(s.size()));
    PutBytes(s.data(), s.size());
  }
  std::string& str() { return out_; }

 private:
  std::string out_;
};

class ByteReader {
 public:
  ByteReader(const std::string& data, std::string where) : data_(data), where_(std::move(where)) {}
  template <typename T>
  bool Get(T* v) {
    if (pos_ + sizeof(T) > data_.size()) return Fail(sizeof(T));
    *v = LoadLittleEndian<T>(data_.data() + pos_);
    pos_ += sizeof(T);
    return true;
  }
  bool GetBytes(void* p, size_t n) {
    if (n == 0) return true;  // `p` may be null then (an empty vector's data())
    if (n > data_.size() - std::min(pos_, data_.size())) return Fail(n);
    std::memcpy(p, data_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  bool GetString(std::string* s) {
    uint32_t n;
    if (!Get(&n)) return false;
    if (n > data_.size() - pos_) return Fail(n);
    s->assign(data_.data() + pos_, n);
    pos_ += n;
    return true;
  }
  // Checks that `count` items of `item_size` bytes can still follow.
  bool CanHold(uint64_t count, size_t item_size) {
    if (item_size != 0 && count > (data_.size() - pos_) / item_size) return Fail(count * item_size);
    return true;
  }
  // Records a content error (as opposed to truncation); returns false.
  bool Invalid(const std::string& why) {
    if (error_.empty()) error_ = absl::StrFormat("%s: %s at byte offset %d", where_, why, pos_);
    return false;
  }
  size_t pos() const { return pos_; }
  const std::string& error() const { return error_; }

 private:
  bool Fail(uint64_t want) {
    if (error_.empty())
      error_ = absl::StrFormat("%s: truncated record: need %d bytes at byte offset %d of %d",
                               where_, want, pos_, data_.size());
    return false;
  }
  const std::string& data_;
  std::string where_;
  size_t pos_ = 0;
  std::string error_;
};

// Clouds: count, per-axis offset and step (float32), then int16 codes.
void PutCloud(ByteWriter& w, const PointCloud& cloud) {
  w.Put<uint32_t>(static_cast<uint32_t>(cloud.rows()));
  if (cloud.rows() == 0) return;
  const Eigen::RowVector3f lo = cloud.colwise().minCoeff();
  const Eigen::RowVector3f hi = cloud.colwise().maxCoeff();
  float step[3];
  for (int k = 0; k < 3; ++k) {
    step[k] = std::max((hi[k] - lo[k]) / 65535.0f, 1e-9f);
    w.Put<float>(lo[k]);
    w.Put<float>(step[k]);
  }
  std::vector<uint16_t> codes(static_cast<size_t>(cloud.rows()) * 3);
  for (int64_t i = 0; i < cloud.rows(); ++i)
    for (int k = 0; k < 3; ++k) {
      const float q = std::round((cloud(i, k) - lo[k]) / step[k]);
      codes[i * 3 + k] = static_cast<uint16_t>(std::clamp(q, 0.0f, 65535.0f));
    }
  w.PutBytes(codes.data(), codes.size() * sizeof(uint16_t));
}

bool GetCloud(ByteReader& r, PointCloud* cloud) {
  uint32_t n;
  if (!r.Get(&n)) return false;
  float lo[3] = {}, step[3] = {};
  for (int k = 0; k < 3 && n > 0; ++k)
    if (!r.Get(&lo[k]) || !r.Get(&step[k])) return false;
  // Sized only once the record is known to hold the points: a corrupt count
  // must not allocate up to 48 GB.
  if (!r.CanHold(uint64_t(n) * 3, sizeof(uint16_t))) return false;
  cloud->resize(n, 3);
  if (n == 0) return true;
  std::vector<uint16_t> codes(size_t(n) * 3);
  if (!r.GetBytes(codes.data(), codes.size() * sizeof(uint16_t))) return false;
  for (uint32_t i = 0; i < n; ++i)
    for (int k = 0; k < 3; ++k) (*cloud)(i, k) = lo[k] + step[k] * codes[i * 3 + k];
  return true;
}

void PutMesh(ByteWriter& w, const TriangleMesh& m) {
  w.Put<uint32_t>(static_cast<uint32_t>(m.num_vertices()));
  w.Put<uint32_t>(static_cast<uint32_t>(m.num_faces()));
  std::vector<float> v(m.vertices.size());
  for (int64_t i = 0; i < m.num_vertices(); ++i)
    for (int k = 0; k < 3; ++k) v[i * 3 + k] = static_cast<float>(m.vertices(i, k));
  w.PutBytes(v.data(), v.size() * sizeof(float));
  w.PutBytes(m.faces.data(), m.faces.size() * sizeof(int32_t));
}

bool GetMesh(ByteReader& r, TriangleMesh* m) {
  uint32_t nv = 0, nf = 0;
  if (!r.Get(&nv) || !r.Get(&nf)) return false;
  if (!r.CanHold(uint64_t(nv) * 3 + uint64_t(nf) * 3, 4)) return false;
  std::vector<float> v(size_t(nv) * 3);
  if (!r.GetBytes(v.data(), v.size() * sizeof(float))) return false;
  m->vertices.resize(nv, 3);
  for (uint32_t i = 0; i < nv; ++i)
    for (int k = 0; k < 3; ++k) m->vertices(i, k) = v[i * 3 + k];
  m->faces.resize(nf, 3);
  if (!r.GetBytes(m->faces.data(), size_t(nf) * 3 * sizeof(int32_t))) return false;
  // Readers index vertices with these unchecked (FCL, label checks).
  for (int64_t i = 0; i < m->faces.size(); ++i)
    if (m->faces.data()[i] < 0 || uint32_t(m->faces.data()[i]) >= nv)
      return r.Invalid(absl::StrFormat("face %d names vertex %d of %d", i / 3,
                                       m->faces.data()[i], nv));
  return true;
}

}  // namespace

std::string EncodePair(const PairSample& p) {
  ByteWriter w;
  w.Put<uint32_t>(kRecordMagic);
  w.Put<uint64_t>(p.pair_index);
  w.Put<uint64_t>(p.seed);
  w.Put<uint8_t>(static_cast<uint8_t>(p.object_category));
  w.PutString(p.object_name);
  w.Put<int32_t>(p.num_scene_objects);
  const Eigen::Matrix4d M = p.X_MC.matrix();
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 4; ++c) w.Put<double>(M(r, c));
  PutCloud(w, p.scene_cloud_M);
  PutCloud(w, p.object_cloud_Q);
  PutMesh(w, p.object_mesh_Q);
  w.Put<uint32_t>(static_cast<uint32_t>(p.poses.rows()));
  w.PutBytes(p.poses.data(), p.poses.size() * sizeof(float));
  w.PutBytes(p.labels.data(), p.labels.size());
  w.Put<uint32_t>(static_cast<uint32_t>(p.scene_meshes_M.size()));
  for (const auto& m : p.scene_meshes_M) PutMesh(w, m);
  return std::move(w.str());
}

absl::StatusOr<PairSample> DecodePair(const std::string& record, const std::string& where) {
  ByteReader r(record, where);
  PairSample p;
  uint32_t magic = 0;
  auto fail = [&]() { return absl::InvalidArgumentError(r.error()); };
  if (!r.Get(&magic)) return fail();
  if (magic != kRecordMagic) return absl::InvalidArgumentError(where + ": not a pair record");
  uint8_t cat = 0;
  if (!r.Get(&p.pair_index) || !r.Get(&p.seed) || !r.Get(&cat) || !r.GetString(&p.object_name) ||
      !r.Get(&p.num_scene_objects))
    return fail();
  if (cat > static_cast<uint8_t>(ShapeCategory::kRobot))
    return absl::InvalidArgumentError(absl::StrCat(where, ": bad category ", int(cat)));
  p.object_category = static_cast<ShapeCategory>(cat);
  Eigen::Matrix4d M = Eigen::Matrix4d::Identity();
  for (int rr = 0; rr < 3; ++rr)
    for (int c = 0; c < 4; ++c)
      if (!r.Get(&M(rr, c))) return fail();
  p.X_MC.matrix() = M;
  if (!GetCloud(r, &p.scene_cloud_M) || !GetCloud(r, &p.object_cloud_Q) ||
      !GetMesh(r, &p.object_mesh_Q))
    return fail();
  uint32_t n;
  if (!r.Get(&n) || !r.CanHold(n, 7 * sizeof(float) + 1)) return fail();
  p.poses.resize(n, 7);
  p.labels.resize(n);
  if (!r.GetBytes(p.poses.data(), size_t(n) * 7 * sizeof(float)) ||
      !r.GetBytes(p.labels.data(), n))
    return fail();
  uint32_t nm;
  if (!r.Get(&nm) || !r.CanHold(nm, 8)) return fail();
  p.scene_meshes_M.resize(nm);
  for (auto& m : p.scene_meshes_M)
    if (!GetMesh(r, &m)) return fail();
  return p;
}

ShardWriter::ShardWriter(std::string path, int zstd_level)
    : path_(std::move(path)), level_(zstd_level) {
  body_.append(kShardMagic, 8);
  AppendLittleEndian<uint32_t>(&body_, kShardFormatVersion);
  AppendLittleEndian<uint32_t>(&body_, 0);  // reserved
}

void ShardWriter::Add(const PairSample& pair) {
  const std::string raw = EncodePair(pair);
  std::string compressed(ZSTD_compressBound(raw.size()), '\0');
  ZSTD_CCtx* ctx = ZSTD_createCCtx();
  ZSTD_CCtx_setParameter(ctx, ZSTD_c_compressionLevel, level_);
  ZSTD_CCtx_setParameter(ctx, ZSTD_c_checksumFlag, 1);
  const size_t n = ZSTD_compress2(ctx, compressed.data(), compressed.size(), raw.data(), raw.size());
  ZSTD_freeCCtx(ctx);
  SCN_CHECK(!ZSTD_isError(n));  // fails only on out-of-memory: an internal failure
  compressed.resize(n);
  offsets_.push_back(body_.size());
  AppendLittleEndian<uint64_t>(&body_, n);
  body_.append(compressed);
}

absl::Status ShardWriter::Close() {
  std::string out = std::move(body_);
  const uint64_t index_offset = out.size();
  const uint64_t count = offsets_.size();
  for (uint64_t o : offsets_) AppendLittleEndian(&out, o);
  AppendLittleEndian(&out, index_offset);
  AppendLittleEndian(&out, count);
  out.append(kFooterMagic, 8);
  return WriteFileAtomic(path_, out);
}

namespace {

// Where a shard's index lies, from its first 12 bytes (magic, version) and
// its last kFooterSize bytes (index offset, count, magic) alone.
struct ShardFrame {
  uint64_t index_offset = 0;
  uint64_t count = 0;
};

absl::StatusOr<ShardFrame> ParseShardFrame(const std::string& path, const char* head,
                                           const char* footer, uint64_t size) {
  if (size < kHeaderSize + kFooterSize || std::memcmp(head, kShardMagic, 8) != 0)
    return absl::InvalidArgumentError(path + ": not a dataset shard (bad magic or too short)");
  const uint32_t version = LoadLittleEndian<uint32_t>(head + 8);
  if (version != kShardFormatVersion)
    return absl::InvalidArgumentError(
        absl::StrFormat("%s: shard format version %d, this build reads %d", path, version,
                        kShardFormatVersion));
  if (std::memcmp(footer + 16, kFooterMagic, 8) != 0)
    return absl::InvalidArgumentError(path + ": truncated shard (no footer)");
  ShardFrame f;
  f.index_offset = LoadLittleEndian<uint64_t>(footer);
  f.count = LoadLittleEndian<uint64_t>(footer + 8);
  if (f.index_offset < kHeaderSize || f.index_offset > size - kFooterSize ||
      f.count != (size - kFooterSize - f.index_offset) / 8)
    return absl::InvalidArgumentError(path + ": corrupt shard index");
  return f;
}

// Pairs in a shard from its header and footer alone (the index entries are
// checked when the shard is opened to be read), so a scan does not read
// every shard whole.
absl::StatusOr<size_t> ShardPairCount(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  if (!f) return absl::NotFoundError("cannot open " + path);
  f.seekg(0, std::ios::end);
  const uint64_t size = static_cast<uint64_t>(f.tellg());
  char head[12] = {}, footer[kFooterSize] = {};
  if (size >= kHeaderSize + kFooterSize) {
    f.seekg(0);
    f.read(head, sizeof(head));
    f.seekg(static_cast<std::streamoff>(size - kFooterSize));
    f.read(footer, sizeof(footer));
    if (!f) std::fill(head, head + sizeof(head), 0);  // unreadable: refused as having no magic
  }
  SCN_ASSIGN_OR_RETURN(const ShardFrame frame, ParseShardFrame(path, head, footer, size));
  return static_cast<size_t>(frame.count);
}

}  // namespace

absl::StatusOr<std::unique_ptr<ShardReader>> ShardReader::Open(const std::string& path) {
  auto data_or = ReadFile(path);
  if (!data_or.ok()) return data_or.status();
  std::unique_ptr<ShardReader> r(new ShardReader());
  r->path_ = path;
  r->data_ = std::move(*data_or);
  const std::string& d = r->data_;
  // Too short for a footer: the frame check refuses it before reading one.
  const char* footer = d.size() >= kFooterSize ? d.data() + d.size() - kFooterSize : d.data();
  SCN_ASSIGN_OR_RETURN(const ShardFrame frame, ParseShardFrame(path, d.data(), footer, d.size()));
  const uint64_t count = frame.count;
  r->offsets_.resize(count);
  for (uint64_t i = 0; i < count; ++i)
    r->offsets_[i] = LoadLittleEndian<uint64_t>(d.data() + frame.index_offset + 8 * i);
  r->offsets_.push_back(frame.index_offset);
  for (size_t i = 0; i < count; ++i) {
    if (r->offsets_[i] < kHeaderSize || r->offsets_[i] + 8 > r->offsets_[i + 1])
      return absl::InvalidArgumentError(
          absl::StrFormat("%s: corrupt index entry %d (byte offset %d)", path, i, r->offsets_[i]));
  }
  return r;
}

absl::StatusOr<PairSample> ShardReader::Read(size_t i) const {
  if (i + 1 >= offsets_.size())
    return absl::OutOfRangeError(absl::StrFormat("%s: pair %d of %d", path_, i, num_pairs()));
  const uint64_t start = offsets_[i];
  const uint64_t len = LoadLittleEndian<uint64_t>(data_.data() + start);
  const std::string where = absl::StrFormat("%s pair %d (byte offset %d)", path_, i, start);
  if (start + 8 + len != offsets_[i + 1]) return absl::InvalidArgumentError(where + ": bad length");
  const char* src = data_.data() + start + 8;
  const unsigned long long raw_size = ZSTD_getFrameContentSize(src, len);
  // The declared size is allocated before decompressing, so it is held to
  // what `len` bytes can expand to: a zstd block of at most 128 KiB costs at
  // least 4 bytes (an RLE block), so a corrupt 12-byte record cannot make the
  // reader allocate and zero 4 GiB.
  const unsigned long long max_raw = (len / 4 + 1) * (128ull << 10);
  if (raw_size == ZSTD_CONTENTSIZE_ERROR || raw_size == ZSTD_CONTENTSIZE_UNKNOWN ||
      raw_size > (1ull << 32) || raw_size > max_raw)
    return absl::InvalidArgumentError(where + ": corrupt compressed record");
  std::string raw(raw_size, '\0');
  const size_t n = ZSTD_decompress(raw.data(), raw.size(), src, len);
  if (ZSTD_isError(n) || n != raw_size)
    return absl::InvalidArgumentError(where + ": " + ZSTD_getErrorName(n));
  return DecodePair(raw, where);
}

absl::StatusOr<DatasetInfo> ScanDataset(const std::string& dir) {
  DatasetInfo info;
  info.dir = dir;
  std::error_code ec;
  if (fs::is_regular_file(dir, ec)) {
    auto r = ShardReader::Open(dir);
    if (!r.ok()) return r.status();
    info.shards.push_back(dir);
    info.shard_sizes.push_back((*r)->num_pairs());
    info.num_pairs = (*r)->num_pairs();
    return info;
  }
  if (!fs::is_directory(dir, ec)) return absl::NotFoundError("no dataset at " + dir);
  for (const auto& e : fs::directory_iterator(dir, ec)) {
    if (e.path().extension() == ".scnd") info.shards.push_back(e.path().string());
  }
  std::sort(info.shards.begin(), info.shards.end());
  if (info.shards.empty()) return absl::NotFoundError(dir + " holds no .scnd shards");
  for (const auto& s : info.shards) {
    auto count = ShardPairCount(s);
    if (!count.ok()) return count.status();
    info.shard_sizes.push_back(*count);
    info.num_pairs += *count;
  }
  auto manifest = ReadFile((fs::path(dir) / "dataset.json").string());
  if (manifest.ok()) info.manifest_json = *manifest;
  return info;
}

namespace {

class ShardDatasetSource : public PairSource {
 public:
  ShardDatasetSource(DatasetInfo info, int64_t max_pairs) : info_(std::move(info)) {
    size_ = max_pairs >= 0 ? std::min<int64_t>(max_pairs, info_.num_pairs) : info_.num_pairs;
  }
  absl::StatusOr<PairSample> Next() override {
    if (emitted_ >= size_) return absl::OutOfRangeError("dataset exhausted");
    while (!reader_ || pos_ >= reader_->num_pairs()) {
      if (shard_ >= info_.shards.size()) return absl::OutOfRangeError("dataset exhausted");
      auto r = ShardReader::Open(info_.shards[shard_++]);
      if (!r.ok()) return r.status();
      reader_ = std::move(*r);
      pos_ = 0;
    }
    ++emitted_;
    return reader_->Read(pos_++);
  }
  absl::Status Rewind() override {
    reader_.reset();
    shard_ = 0;
    pos_ = 0;
    emitted_ = 0;
    return absl::OkStatus();
  }
  int64_t size() const override { return size_; }

 private:
  DatasetInfo info_;
  int64_t size_;
  std::unique_ptr<ShardReader> reader_;
  size_t shard_ = 0, pos_ = 0;
  int64_t emitted_ = 0;
};

}  // namespace

absl::StatusOr<std::unique_ptr<PairSource>> OpenDataset(const std::string& path,
                                                        int64_t max_pairs) {
  auto info = ScanDataset(path);
  if (!info.ok()) return info.status();
  return std::unique_ptr<PairSource>(new ShardDatasetSource(std::move(*info), max_pairs));
}

absl::Status GenerateDataset(const PairGenerator& generator, const GenerateOptions& options,
                             const std::string& generator_json) {
  if (options.num_pairs <= 0 || options.pairs_per_shard <= 0)
    return absl::InvalidArgumentError("generate: --pairs and --pairs-per-shard must be positive");
  std::error_code ec;
  fs::create_directories(options.out_dir, ec);
  if (ec) return absl::PermissionDeniedError("cannot create " + options.out_dir + ": " + ec.message());

  // The manifest pins what the shards contain; resuming with other
  // parameters would silently mix datasets, so it is refused.
  nlohmann::json manifest;
  manifest["format"] = "scn-dataset";
  manifest["format_version"] = kShardFormatVersion;
  manifest["seed"] = options.seed;
  manifest["num_pairs"] = options.num_pairs;
  manifest["pairs_per_shard"] = options.pairs_per_shard;
  manifest["generator"] = nlohmann::json::parse(generator_json);
  const std::string manifest_path = (fs::path(options.out_dir) / "dataset.json").string();
  // Pair i depends only on the seed and the generator parameters, so a
  // dataset may be grown by resuming with a larger --pairs.
  auto existing = ReadFile(manifest_path);
  if (existing.ok()) {
    nlohmann::json old = nlohmann::json::parse(*existing, nullptr, false);
    nlohmann::json a = old, b = manifest;
    if (a.is_object()) a.erase("num_pairs");
    b.erase("num_pairs");
    if (a != b)
      return absl::FailedPreconditionError(options.out_dir +
                                           " holds a dataset made with other parameters; "
                                           "use a new --out directory");
  }
  {
    auto st = WriteFileAtomic(manifest_path, manifest.dump(2) + "\n");
    if (!st.ok()) return st;
  }

  const int64_t num_shards = (options.num_pairs + options.pairs_per_shard - 1) / options.pairs_per_shard;
  std::vector<int64_t> todo;
  int64_t done_pairs = 0;
  for (int64_t s = 0; s < num_shards; ++s) {
    const int64_t begin = s * options.pairs_per_shard;
    const int64_t count = std::min<int64_t>(options.pairs_per_shard, options.num_pairs - begin);
    const std::string path =
        (fs::path(options.out_dir) / absl::StrFormat("shard-%05d.scnd", s)).string();
    auto r = ShardReader::Open(path);
    if (r.ok() && static_cast<int64_t>((*r)->num_pairs()) == count) {
      done_pairs += count;
      continue;
    }
    todo.push_back(s);
  }
  ProgressBar bar(options.num_pairs, "generate", options.progress);
  bar.Advance(done_pairs);
  const int threads = std::max(1, options.threads);
  for (int64_t s : todo) {
    const int64_t begin = s * options.pairs_per_shard;
    const int64_t count = std::min<int64_t>(options.pairs_per_shard, options.num_pairs - begin);
    std::vector<PairSample> pairs(count);
    // One pair a chunk (pairs take tens of ms and vary); the first failing
    // pair stops the shard and is returned.
    SCN_RETURN_IF_ERROR(ParallelFor(count, 1, threads, [&](int64_t b, int64_t e) -> absl::Status {
      for (int64_t i = b; i < e; ++i) {
        SCN_ASSIGN_OR_RETURN(GeneratedPair g, generator.Generate(static_cast<uint64_t>(begin + i)));
        pairs[i] = std::move(g.sample);
        bar.Advance();
      }
      return absl::OkStatus();
    }));
    ShardWriter writer((fs::path(options.out_dir) / absl::StrFormat("shard-%05d.scnd", s)).string(),
                       options.zstd_level);
    for (const auto& p : pairs) writer.Add(p);
    auto st = writer.Close();
    if (!st.ok()) return st;
  }
  bar.Finish();
  return absl::OkStatus();
}

}  // namespace scn
