#include "core/record/mcap_writer.h"

#include <zlib.h>
#include <zstd.h>

#include <algorithm>
#include <cerrno>
#include <cstring>
#include <optional>

#include "absl/strings/str_cat.h"
#include "core/common/byte_order.h"
#include "core/common/status.h"

namespace scn::record {
namespace {

// Field encodings of the specification: strings and byte arrays carry a
// uint32 length, maps and arrays a uint32 length in bytes.
void PutString(std::string* out, std::string_view s) {
  AppendLittleEndian<uint32_t>(out, static_cast<uint32_t>(s.size()));
  out->append(s.data(), s.size());
}

// <opcode><uint64 content length><content>
std::string Record(McapOp op, std::string_view content) {
  std::string r;
  r.reserve(9 + content.size());
  r.push_back(static_cast<char>(op));
  AppendLittleEndian<uint64_t>(&r, content.size());
  r.append(content.data(), content.size());
  return r;
}

uint32_t Crc32(uint32_t crc, std::string_view bytes) {
  // zlib's crc32 takes a uInt length: feed large buffers in pieces.
  const char* p = bytes.data();
  size_t left = bytes.size();
  while (left > 0) {
    const uInt n = static_cast<uInt>(std::min<size_t>(left, 1u << 30));
    crc = static_cast<uint32_t>(::crc32(crc, reinterpret_cast<const Bytef*>(p), n));
    p += n;
    left -= n;
  }
  return crc;
}

}  // namespace

absl::StatusOr<std::unique_ptr<McapWriter>> McapWriter::Create(const std::string& path,
                                                               const McapWriterOptions& options) {
  if (options.chunk_size == 0)
    return absl::InvalidArgumentError("McapWriter: chunk_size must be positive");
  if (options.zstd_level < ZSTD_minCLevel() || options.zstd_level > ZSTD_maxCLevel())
    return absl::InvalidArgumentError(absl::StrCat("McapWriter: zstd_level ", options.zstd_level,
                                                   " is outside [", ZSTD_minCLevel(), ", ",
                                                   ZSTD_maxCLevel(), "]"));
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr)
    return absl::InternalError(
        absl::StrCat("McapWriter: cannot create ", path, ": ", std::strerror(errno)));
  std::unique_ptr<McapWriter> w(new McapWriter(f, path, options));
  std::string header;
  PutString(&header, options.profile);
  PutString(&header, options.library);
  SCN_RETURN_IF_ERROR(w->WriteOut(kMcapMagic));
  SCN_RETURN_IF_ERROR(w->WriteOut(Record(McapOp::kHeader, header)));
  // Every chunk buffer the writer will circulate (the open one, two queued,
  // one being compressed), made and touched now: fresh memory is slow to
  // touch, and the first chunks would otherwise pay for it in Write.
  const size_t capacity = options.chunk_size + options.chunk_size / 2;
  w->chunk_.records.resize(capacity);
  w->chunk_.records.clear();
  for (int i = 0; i < 3; ++i) {
    std::string spare(capacity, '\0');
    spare.clear();
    (void)w->spare_.TryPush(std::move(spare));
  }
  if (options.background) {
    McapWriter* raw = w.get();
    w->worker_ = std::thread([raw] {
      while (std::optional<PendingChunk> chunk = raw->work_.Pop()) raw->WriteChunk(&*chunk);
    });
  }
  return w;
}

McapWriter::McapWriter(std::FILE* file, const std::string& path, const McapWriterOptions& options)
    : file_(file), path_(path), options_(options) {}

McapWriter::~McapWriter() { (void)Close(); }

absl::Status McapWriter::Fail(absl::Status status) {
  std::lock_guard<std::mutex> lock(mu_);
  if (error_.ok()) error_ = status;
  return error_;
}

absl::Status McapWriter::Error() const {
  std::lock_guard<std::mutex> lock(mu_);
  return error_;
}

McapWriterStats McapWriter::stats() const {
  std::lock_guard<std::mutex> lock(mu_);
  return stats_;
}

absl::Status McapWriter::WriteOut(std::string_view bytes) {
  SCN_RETURN_IF_ERROR(Error());
  if (std::fwrite(bytes.data(), 1, bytes.size(), file_) != bytes.size())
    return Fail(absl::InternalError(
        absl::StrCat("McapWriter: writing ", path_, ": ", std::strerror(errno))));
  data_crc_ = Crc32(data_crc_, bytes);
  position_ += bytes.size();
  std::lock_guard<std::mutex> lock(mu_);
  stats_.file_bytes = position_;
  return absl::OkStatus();
}

absl::StatusOr<uint16_t> McapWriter::AddSchema(const std::string& name,
                                               const std::string& encoding,
                                               std::string_view data) {
  if (closed_) return absl::FailedPreconditionError("McapWriter: closed");
  SCN_RETURN_IF_ERROR(Error());
  if (name.empty() || encoding.empty())
    return absl::InvalidArgumentError("McapWriter: a schema needs a name and an encoding");
  if (schema_records_.size() >= UINT16_MAX)
    return absl::ResourceExhaustedError("McapWriter: too many schemas");
  const uint16_t id = static_cast<uint16_t>(schema_records_.size() + 1);
  std::string content;
  AppendLittleEndian<uint16_t>(&content, id);
  PutString(&content, name);
  PutString(&content, encoding);
  PutString(&content, data);
  schema_records_.push_back(Record(McapOp::kSchema, content));
  chunk_.records += schema_records_.back();
  return id;
}

absl::StatusOr<uint16_t> McapWriter::AddChannel(
    uint16_t schema_id, const std::string& topic, const std::string& message_encoding,
    const std::map<std::string, std::string>& metadata) {
  if (closed_) return absl::FailedPreconditionError("McapWriter: closed");
  SCN_RETURN_IF_ERROR(Error());
  if (schema_id > schema_records_.size())
    return absl::InvalidArgumentError(absl::StrCat("McapWriter: no schema ", schema_id));
  if (topic.empty() || message_encoding.empty())
    return absl::InvalidArgumentError("McapWriter: a channel needs a topic and an encoding");
  if (topics_.count(topic))
    return absl::InvalidArgumentError(absl::StrCat("McapWriter: topic ", topic, " exists"));
  if (channel_records_.size() >= UINT16_MAX)
    return absl::ResourceExhaustedError("McapWriter: too many channels");
  const uint16_t id = static_cast<uint16_t>(channel_records_.size() + 1);
  std::string content;
  AppendLittleEndian<uint16_t>(&content, id);
  AppendLittleEndian<uint16_t>(&content, schema_id);
  PutString(&content, topic);
  PutString(&content, message_encoding);
  std::string map;
  for (const auto& [k, v] : metadata) {  // std::map: keys sorted, as readers compare maps
    PutString(&map, k);
    PutString(&map, v);
  }
  PutString(&content, map);
  channel_records_.push_back(Record(McapOp::kChannel, content));
  chunk_.records += channel_records_.back();
  topics_[topic] = id;
  sequence_.push_back(0);
  return id;
}

absl::Status McapWriter::Write(uint16_t channel_id, uint64_t log_time_ns,
                               uint64_t publish_time_ns, std::string_view data) {
  return WriteWith(channel_id, log_time_ns, publish_time_ns, data.size(),
                   [&](char* out) { std::memcpy(out, data.data(), data.size()); });
}

absl::Status McapWriter::WriteWith(uint16_t channel_id, uint64_t log_time_ns,
                                   uint64_t publish_time_ns, size_t size,
                                   const std::function<void(char* out)>& fill) {
  if (closed_) return absl::FailedPreconditionError("McapWriter: closed");
  SCN_RETURN_IF_ERROR(Error());
  if (channel_id == 0 || channel_id > channel_records_.size())
    return absl::InvalidArgumentError(absl::StrCat("McapWriter: no channel ", channel_id));
  std::string& out = chunk_.records;
  const uint64_t offset = out.size();
  out.push_back(static_cast<char>(McapOp::kMessage));
  AppendLittleEndian<uint64_t>(&out, 2 + 4 + 8 + 8 + size);
  AppendLittleEndian<uint16_t>(&out, channel_id);
  AppendLittleEndian<uint32_t>(&out, sequence_[channel_id - 1]++);
  AppendLittleEndian<uint64_t>(&out, log_time_ns);
  AppendLittleEndian<uint64_t>(&out, publish_time_ns);
  out.resize(out.size() + size);
  if (size > 0) fill(out.data() + out.size() - size);
  chunk_.index[channel_id].emplace_back(log_time_ns, offset);
  chunk_.start_ns = std::min(chunk_.start_ns, log_time_ns);
  chunk_.end_ns = std::max(chunk_.end_ns, log_time_ns);
  first_time_ns_ = std::min(first_time_ns_, log_time_ns);
  last_time_ns_ = std::max(last_time_ns_, log_time_ns);
  ++channel_counts_[channel_id];
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.messages;
  }
  if (out.size() >= options_.chunk_size) return FlushChunk();
  return absl::OkStatus();
}

absl::Status McapWriter::FlushChunk() {
  if (chunk_.records.empty()) return absl::OkStatus();
  PendingChunk full = std::move(chunk_);
  chunk_ = PendingChunk();
  if (std::optional<std::string> spare = spare_.TryPop()) chunk_.records = std::move(*spare);
  chunk_.records.clear();  // keeps the buffer's memory
  if (!options_.background) {
    WriteChunk(&full);
  } else if (!work_.Push(std::move(full))) {
    return Fail(absl::InternalError("McapWriter: the writer thread has stopped"));
  }
  return Error();
}

void McapWriter::WriteChunk(PendingChunk* chunk) {
  if (!Error().ok()) return;
  const std::string& records = chunk->records;
  compressed_.resize(ZSTD_compressBound(records.size()));
  const size_t n = ZSTD_compress(compressed_.data(), compressed_.size(), records.data(),
                                 records.size(), options_.zstd_level);
  if (ZSTD_isError(n)) {
    (void)Fail(absl::InternalError(absl::StrCat("McapWriter: zstd: ", ZSTD_getErrorName(n))));
    return;
  }
  const std::string_view compressed(compressed_.data(), n);
  // A chunk of schemas and channels only has no messages: its times are 0.
  const bool has_messages = !chunk->index.empty();
  const uint64_t start_ns = has_messages ? chunk->start_ns : 0;
  const uint64_t end_ns = has_messages ? chunk->end_ns : 0;
  std::string content;
  AppendLittleEndian<uint64_t>(&content, start_ns);
  AppendLittleEndian<uint64_t>(&content, end_ns);
  AppendLittleEndian<uint64_t>(&content, records.size());
  AppendLittleEndian<uint32_t>(&content, Crc32(0, records));
  PutString(&content, "zstd");
  AppendLittleEndian<uint64_t>(&content, compressed.size());
  // The record's head, then the compressed bytes straight from their buffer.
  std::string head;
  head.push_back(static_cast<char>(McapOp::kChunk));
  AppendLittleEndian<uint64_t>(&head, content.size() + compressed.size());
  const uint64_t chunk_start = position_;
  if (!WriteOut(head).ok() || !WriteOut(content).ok() || !WriteOut(compressed).ok()) return;
  const uint64_t chunk_length = position_ - chunk_start;

  // One MessageIndex per channel, entries in log time order.
  std::string offsets;  // Map<uint16 channel, uint64 offset of its MessageIndex>
  const uint64_t index_start = position_;
  for (auto& [channel, entries] : chunk->index) {
    std::stable_sort(entries.begin(), entries.end(),
                     [](const auto& a, const auto& b) { return a.first < b.first; });
    std::string index;
    AppendLittleEndian<uint16_t>(&index, channel);
    AppendLittleEndian<uint32_t>(&index, static_cast<uint32_t>(entries.size() * 16));
    for (const auto& [time_ns, offset] : entries) {
      AppendLittleEndian<uint64_t>(&index, time_ns);
      AppendLittleEndian<uint64_t>(&index, offset);
    }
    AppendLittleEndian<uint16_t>(&offsets, channel);
    AppendLittleEndian<uint64_t>(&offsets, position_);
    if (!WriteOut(Record(McapOp::kMessageIndex, index)).ok()) return;
  }
  std::string ci;
  AppendLittleEndian<uint64_t>(&ci, start_ns);
  AppendLittleEndian<uint64_t>(&ci, end_ns);
  AppendLittleEndian<uint64_t>(&ci, chunk_start);
  AppendLittleEndian<uint64_t>(&ci, chunk_length);
  PutString(&ci, offsets);
  AppendLittleEndian<uint64_t>(&ci, position_ - index_start);
  PutString(&ci, "zstd");
  AppendLittleEndian<uint64_t>(&ci, compressed.size());
  AppendLittleEndian<uint64_t>(&ci, records.size());
  chunk_index_records_.push_back(Record(McapOp::kChunkIndex, ci));
  {
    std::lock_guard<std::mutex> lock(mu_);
    ++stats_.chunks;
    stats_.uncompressed_bytes += records.size();
  }
  chunk->records.clear();
  (void)spare_.TryPush(std::move(chunk->records));
}

absl::Status McapWriter::Close() {
  if (closed_) return Error();
  closed_ = true;
  absl::Status status = FlushChunk();
  // The worker writes what is queued, then the summary follows here.
  work_.Close();
  if (worker_.joinable()) worker_.join();
  if (status.ok()) status = Error();
  if (status.ok()) {
    std::string data_end;
    AppendLittleEndian<uint32_t>(&data_end, data_crc_);
    status = WriteOut(Record(McapOp::kDataEnd, data_end));
  }
  if (status.ok()) {
    // The summary: one group per record kind, each with its SummaryOffset.
    const uint64_t summary_start = position_;
    uint32_t summary_crc = 0;
    std::string summary_offsets;
    auto group = [&](McapOp op, const std::vector<std::string>& records) -> absl::Status {
      if (records.empty()) return absl::OkStatus();
      const uint64_t start = position_;
      for (const std::string& r : records) {
        SCN_RETURN_IF_ERROR(WriteOut(r));
        summary_crc = Crc32(summary_crc, r);
      }
      std::string so;
      so.push_back(static_cast<char>(op));
      AppendLittleEndian<uint64_t>(&so, start);
      AppendLittleEndian<uint64_t>(&so, position_ - start);
      summary_offsets += Record(McapOp::kSummaryOffset, so);
      return absl::OkStatus();
    };
    std::string st;
    const uint64_t messages = stats().messages;
    AppendLittleEndian<uint64_t>(&st, messages);
    AppendLittleEndian<uint16_t>(&st, static_cast<uint16_t>(schema_records_.size()));
    AppendLittleEndian<uint32_t>(&st, static_cast<uint32_t>(channel_records_.size()));
    AppendLittleEndian<uint32_t>(&st, 0);  // attachments
    AppendLittleEndian<uint32_t>(&st, 0);  // metadata
    AppendLittleEndian<uint32_t>(&st, static_cast<uint32_t>(chunk_index_records_.size()));
    AppendLittleEndian<uint64_t>(&st, messages ? first_time_ns_ : 0);
    AppendLittleEndian<uint64_t>(&st, messages ? last_time_ns_ : 0);
    std::string counts;
    for (const auto& [channel, count] : channel_counts_) {
      AppendLittleEndian<uint16_t>(&counts, channel);
      AppendLittleEndian<uint64_t>(&counts, count);
    }
    PutString(&st, counts);
    status = group(McapOp::kSchema, schema_records_);
    if (status.ok()) status = group(McapOp::kChannel, channel_records_);
    if (status.ok()) status = group(McapOp::kStatistics, {Record(McapOp::kStatistics, st)});
    if (status.ok()) status = group(McapOp::kChunkIndex, chunk_index_records_);
    const uint64_t summary_offset_start = position_;
    if (status.ok()) {
      status = WriteOut(summary_offsets);
      summary_crc = Crc32(summary_crc, summary_offsets);
    }
    if (status.ok()) {
      // The footer's CRC covers the summary, the offsets and the footer up
      // to the CRC field itself.
      std::string footer;
      footer.push_back(static_cast<char>(McapOp::kFooter));
      AppendLittleEndian<uint64_t>(&footer, 8 + 8 + 4);
      AppendLittleEndian<uint64_t>(&footer, summary_start);
      AppendLittleEndian<uint64_t>(&footer, summary_offset_start);
      summary_crc = Crc32(summary_crc, footer);
      AppendLittleEndian<uint32_t>(&footer, summary_crc);
      status = WriteOut(footer);
    }
    if (status.ok()) status = WriteOut(kMcapMagic);
  }
  if (std::fclose(file_) != 0 && status.ok())
    status = absl::InternalError(
        absl::StrCat("McapWriter: closing ", path_, ": ", std::strerror(errno)));
  file_ = nullptr;
  if (!status.ok()) return Fail(status);
  return absl::OkStatus();
}

}  // namespace scn::record
