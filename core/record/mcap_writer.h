// An MCAP file writer (the robotics log container that Foxglove, Lichtblick
// and the mcap tools read), written from the public MCAP specification
// (major version 0). No serialization of its own: a schema and a message
// are bytes in the encoding their records name (the planner's recorder uses
// "protobuf", the schema a serialized FileDescriptorSet).
//
// Layout written, so that a reader can seek by time without scanning:
//   magic, Header,
//   data section: Chunk (zstd, with the CRC-32 of its uncompressed records)
//     followed by one MessageIndex per channel it holds, repeated; Schema
//     and Channel records go into the chunk open when they are added;
//   DataEnd (CRC-32 of every byte before it, the leading magic included),
//   summary section: every Schema, every Channel, Statistics, every
//     ChunkIndex, each kind a group;
//   summary offset section: one SummaryOffset per group;
//   Footer (offsets of both sections, CRC-32 of the summary from its start
//     through the footer's offset fields), magic.
// Integers are little-endian; times are nanoseconds (here since the Unix
// epoch, as Foxglove expects).
//
// Compression and file writes run on a thread of the writer's own (unless
// options.background is false), so that a caller's Write costs a copy into
// the open chunk: at most two full chunks wait for it before Write blocks.
// Chunk buffers are recycled (fresh memory is slow to touch).
//
// Errors: InvalidArgument for a bad call (an unknown schema or channel, a
// second channel on one topic), which writes nothing; Internal for a failed
// write or compression, after which every call fails (an error of the
// background thread shows in the next call). Not thread-safe: one thread
// calls a writer.
#pragma once

#include <cstdint>
#include <cstdio>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <string_view>
#include <thread>
#include <vector>

#include "absl/status/status.h"
#include "absl/status/statusor.h"
#include "core/common/bounded_queue.h"

namespace scn::record {

// Record opcodes of the specification.
enum class McapOp : uint8_t {
  kHeader = 0x01,
  kFooter = 0x02,
  kSchema = 0x03,
  kChannel = 0x04,
  kMessage = 0x05,
  kChunk = 0x06,
  kMessageIndex = 0x07,
  kChunkIndex = 0x08,
  kStatistics = 0x0B,
  kSummaryOffset = 0x0E,
  kDataEnd = 0x0F,
};

// The 8 bytes a file starts and ends with: 0x89 "MCAP" '0' "\r\n".
inline constexpr std::string_view kMcapMagic{"\x89MCAP0\r\n", 8};

struct McapWriterOptions {
  std::string profile;                 // Header profile ("" : none in particular)
  std::string library = "scn-record";  // Header library
  // A chunk is compressed and written once its uncompressed records reach
  // this size (bytes): readers decompress whole chunks, so smaller chunks
  // seek finer; larger ones compress better.
  size_t chunk_size = 4 << 20;
  int zstd_level = 1;  // fast: recording must not slow an episode down
  bool background = true;  // compress and write on the writer's thread
};

struct McapWriterStats {
  uint64_t messages = 0, chunks = 0;
  uint64_t uncompressed_bytes = 0;  // chunk records before compression
  uint64_t file_bytes = 0;          // written so far
};

class McapWriter {
 public:
  // Creates (truncates) `path` and writes the magic and Header.
  // InvalidArgument for bad options, Internal when the file cannot be made.
  static absl::StatusOr<std::unique_ptr<McapWriter>> Create(const std::string& path,
                                                            const McapWriterOptions& options = {});
  ~McapWriter();  // Close()s if the caller did not (its error is then lost)
  McapWriter(const McapWriter&) = delete;
  McapWriter& operator=(const McapWriter&) = delete;

  // A schema: `name` (e.g. "foxglove.PointCloud"), `encoding` ("protobuf")
  // and its `data` (e.g. a FileDescriptorSet). Returns its id (1, 2, ...).
  absl::StatusOr<uint16_t> AddSchema(const std::string& name, const std::string& encoding,
                                     std::string_view data);
  // A channel on `topic` whose messages are `message_encoding` of schema
  // `schema_id` (0: schemaless). One channel per topic.
  absl::StatusOr<uint16_t> AddChannel(uint16_t schema_id, const std::string& topic,
                                      const std::string& message_encoding,
                                      const std::map<std::string, std::string>& metadata = {});
  // One message. log_time_ns: when it was recorded; publish_time_ns: when
  // the thing it describes happened (both ns since the Unix epoch).
  absl::Status Write(uint16_t channel_id, uint64_t log_time_ns, uint64_t publish_time_ns,
                     std::string_view data);
  // The same for a message of `size` bytes that `fill` writes in place
  // (straight into the open chunk: a serializer's output needs no buffer
  // of its own).
  absl::Status WriteWith(uint16_t channel_id, uint64_t log_time_ns, uint64_t publish_time_ns,
                         size_t size, const std::function<void(char* out)>& fill);
  // Writes the last chunk, the summary and the footer, and closes the file.
  // A second call does nothing.
  absl::Status Close();

  McapWriterStats stats() const;
  const std::string& path() const { return path_; }

 private:
  // A full chunk on its way to the file: its uncompressed records, its
  // time span and, per channel, (log time, offset into the records) of
  // each message.
  struct PendingChunk {
    std::string records;
    std::map<uint16_t, std::vector<std::pair<uint64_t, uint64_t>>> index;
    uint64_t start_ns = UINT64_MAX, end_ns = 0;
  };
  McapWriter(std::FILE* file, const std::string& path, const McapWriterOptions& options);
  absl::Status WriteOut(std::string_view bytes);  // to the file, into the data CRC
  absl::Status FlushChunk();                      // hands the open chunk on
  void WriteChunk(PendingChunk* chunk);           // compresses and writes it
  absl::Status Fail(absl::Status status);
  absl::Status Error() const;

  std::FILE* file_;
  std::string path_;
  McapWriterOptions options_;
  bool closed_ = false;
  std::vector<std::string> schema_records_, channel_records_;  // for the summary
  std::map<std::string, uint16_t> topics_;
  std::vector<uint32_t> sequence_;  // next sequence number per channel (index id - 1)
  std::map<uint16_t, uint64_t> channel_counts_;
  uint64_t first_time_ns_ = UINT64_MAX, last_time_ns_ = 0;
  PendingChunk chunk_;  // the open chunk
  // The file side: the caller's thread before the worker starts and after
  // it ends, the worker's in between.
  uint64_t position_ = 0;  // bytes written
  uint32_t data_crc_ = 0;  // CRC-32 of every byte written until DataEnd
  std::string compressed_;
  std::vector<std::string> chunk_index_records_;
  BoundedQueue<PendingChunk> work_{2};
  BoundedQueue<std::string> spare_{4};  // emptied chunk buffers
  std::thread worker_;
  mutable std::mutex mu_;  // error_, stats_
  absl::Status error_;
  McapWriterStats stats_;
};

}  // namespace scn::record
