// A minimal MCAP reader for tests, independent of the writer's code: it
// walks every record of a file, decompresses each zstd chunk, and checks
// what the specification lets a reader check: both magics, the chunk CRCs,
// the data section CRC, the summary CRC, the summary offsets, every
// ChunkIndex against its chunk and MessageIndex records, and the
// Statistics against the messages found. Problems are collected as text
// (empty: the file is sound).
#pragma once

#include <zlib.h>
#include <zstd.h>

#include <cstdint>
#include <map>
#include <string>
#include <vector>

#include "core/common/byte_order.h"

namespace scn::testing {

struct McapTestMessage {
  uint16_t channel = 0;
  uint32_t sequence = 0;
  uint64_t log_time = 0, publish_time = 0;
  std::string data;
};

struct McapTestFile {
  std::vector<std::string> problems;
  std::string profile, library;
  struct Schema { std::string name, encoding, data; };
  struct Channel { uint16_t schema = 0; std::string topic, encoding; std::map<std::string, std::string> metadata; };
  std::map<uint16_t, Schema> schemas;    // as found in the data section
  std::map<uint16_t, Channel> channels;
  std::vector<McapTestMessage> messages;  // in file order
  std::map<uint8_t, int> summary_ops;     // record counts of the summary section
  int chunks = 0, chunk_indexes = 0, message_indexes = 0;
  uint64_t stats_messages = 0;
  uint32_t stats_chunks = 0;
  uint16_t stats_schemas = 0;
  uint32_t stats_channels = 0;
  const Channel* FindTopic(const std::string& topic) const {
    for (const auto& [id, c] : channels)
      if (c.topic == topic) return &c;
    return nullptr;
  }
  std::vector<const McapTestMessage*> On(const std::string& topic) const {
    std::vector<const McapTestMessage*> out;
    for (const auto& [id, c] : channels)
      if (c.topic == topic)
        for (const McapTestMessage& m : messages)
          if (m.channel == id) out.push_back(&m);
    return out;
  }
};

namespace mcap_internal {

struct Cursor {
  const std::string& s;
  size_t at = 0;
  bool bad = false;
  bool Has(size_t n) { if (at + n > s.size()) bad = true; return !bad; }
  template <typename T> T Get() {
    if (!Has(sizeof(T))) return T{};
    T v = LoadLittleEndian<T>(s.data() + at);
    at += sizeof(T);
    return v;
  }
  std::string Bytes(size_t n) {
    if (!Has(n)) return {};
    std::string r = s.substr(at, n);
    at += n;
    return r;
  }
  std::string Str() { return Bytes(Get<uint32_t>()); }
};

inline uint32_t Crc(const std::string& s, size_t from, size_t to) {
  return static_cast<uint32_t>(
      ::crc32(0, reinterpret_cast<const Bytef*>(s.data() + from), static_cast<uInt>(to - from)));
}

}  // namespace mcap_internal

// Reads `bytes` (a whole file).
inline McapTestFile ReadMcapForTest(const std::string& bytes) {
  using mcap_internal::Cursor;
  McapTestFile f;
  auto problem = [&](const std::string& p) { f.problems.push_back(p); };
  const std::string magic("\x89MCAP0\r\n", 8);
  if (bytes.size() < 16 + 9 + 20 || bytes.compare(0, 8, magic) != 0 ||
      bytes.compare(bytes.size() - 8, 8, magic) != 0) {
    problem("bad magic or too short");
    return f;
  }
  // Footer: the last record before the trailing magic (9 + 20 bytes).
  const size_t footer_at = bytes.size() - 8 - 29;
  Cursor fc{bytes, footer_at};
  if (fc.Get<uint8_t>() != 0x02 || fc.Get<uint64_t>() != 20) problem("no footer");
  const uint64_t summary_start = fc.Get<uint64_t>();
  const uint64_t summary_offset_start = fc.Get<uint64_t>();
  const uint32_t summary_crc = fc.Get<uint32_t>();
  if (summary_start == 0 || summary_start > footer_at) problem("bad summary start");
  if (mcap_internal::Crc(bytes, summary_start, footer_at + 9 + 16) != summary_crc)
    problem("summary CRC mismatch");

  Cursor c{bytes, 8};
  bool data_end = false;
  std::map<uint16_t, uint64_t> counted;
  std::map<uint64_t, std::vector<std::pair<uint16_t, uint64_t>>> chunk_message_indexes;  // chunk offset -> (channel, record offset)
  std::map<uint64_t, std::string> chunk_records;  // chunk offset -> uncompressed records
  uint64_t last_chunk = 0;
  auto parse_inner = [&](const std::string& records, bool in_chunk) {
    Cursor r{records, 0};
    while (r.at < records.size() && !r.bad) {
      const uint8_t op = r.Get<uint8_t>();
      const uint64_t len = r.Get<uint64_t>();
      if (!r.Has(len)) break;
      const std::string body = records.substr(r.at, len);
      r.at += len;
      Cursor b{body, 0};
      if (op == 0x03) {
        const uint16_t id = b.Get<uint16_t>();
        McapTestFile::Schema s;
        s.name = b.Str();
        s.encoding = b.Str();
        s.data = b.Str();
        f.schemas[id] = s;
      } else if (op == 0x04) {
        const uint16_t id = b.Get<uint16_t>();
        McapTestFile::Channel ch;
        ch.schema = b.Get<uint16_t>();
        ch.topic = b.Str();
        ch.encoding = b.Str();
        const std::string map = b.Str();
        Cursor m{map, 0};
        while (m.at < map.size() && !m.bad) {
          std::string k = m.Str();
          ch.metadata[k] = m.Str();
        }
        if (ch.schema != 0 && !f.schemas.count(ch.schema)) problem("channel before its schema");
        f.channels[id] = ch;
      } else if (op == 0x05) {
        McapTestMessage msg;
        msg.channel = b.Get<uint16_t>();
        msg.sequence = b.Get<uint32_t>();
        msg.log_time = b.Get<uint64_t>();
        msg.publish_time = b.Get<uint64_t>();
        msg.data = body.substr(std::min<size_t>(b.at, body.size()));
        if (!f.channels.count(msg.channel)) problem("message before its channel");
        if (!in_chunk) problem("message outside a chunk");
        ++counted[msg.channel];
        f.messages.push_back(std::move(msg));
      } else {
        problem("unexpected record in a chunk: " + std::to_string(op));
      }
      if (b.bad) problem("truncated record " + std::to_string(op));
    }
    if (r.bad || r.at != records.size()) problem("chunk records do not end on a record");
  };
  // Header first.
  if (c.Get<uint8_t>() != 0x01) problem("no header");
  {
    const uint64_t len = c.Get<uint64_t>();
    Cursor h{bytes, c.at};
    f.profile = h.Str();
    f.library = h.Str();
    c.at += len;
  }
  while (!c.bad && c.at < summary_start) {
    const size_t rec_at = c.at;
    const uint8_t op = c.Get<uint8_t>();
    const uint64_t len = c.Get<uint64_t>();
    if (!c.Has(len)) break;
    const std::string body = bytes.substr(c.at, len);
    c.at += len;
    Cursor b{body, 0};
    if (op == 0x06) {
      ++f.chunks;
      last_chunk = rec_at;
      b.Get<uint64_t>();
      b.Get<uint64_t>();
      const uint64_t usize = b.Get<uint64_t>();
      const uint32_t ucrc = b.Get<uint32_t>();
      const std::string compression = b.Str();
      const uint64_t csize = b.Get<uint64_t>();
      const std::string payload = b.Bytes(csize);
      std::string records(usize, '\0');
      if (compression != "zstd") problem("chunk compression " + compression);
      const size_t n = ZSTD_decompress(records.data(), records.size(), payload.data(), payload.size());
      if (ZSTD_isError(n) || n != usize) problem("chunk does not decompress to its size");
      if (mcap_internal::Crc(records, 0, records.size()) != ucrc) problem("chunk CRC mismatch");
      chunk_records[rec_at] = records;
      parse_inner(records, true);
    } else if (op == 0x07) {
      ++f.message_indexes;
      const uint16_t channel = b.Get<uint16_t>();
      chunk_message_indexes[last_chunk].emplace_back(channel, rec_at);
      const uint32_t n = b.Get<uint32_t>();
      uint64_t prev = 0;
      for (uint32_t i = 0; i < n / 16; ++i) {
        const uint64_t t = b.Get<uint64_t>();
        const uint64_t off = b.Get<uint64_t>();
        if (t < prev) problem("message index out of time order");
        prev = t;
        // The offset is into the chunk's uncompressed records and names a
        // message of this channel.
        const std::string& recs = chunk_records[last_chunk];
        if (off + 23 > recs.size() || recs[off] != 0x05 ||
            LoadLittleEndian<uint16_t>(recs.data() + off + 9) != channel ||
            LoadLittleEndian<uint64_t>(recs.data() + off + 15) != t)
          problem("message index entry does not point at its message");
      }
    } else if (op == 0x0F) {
      data_end = true;
      if (mcap_internal::Crc(bytes, 0, rec_at) != b.Get<uint32_t>()) problem("data section CRC mismatch");
      if (c.at != summary_start) problem("summary does not follow DataEnd");
    } else {
      parse_inner(bytes.substr(rec_at, 9 + len), false);
    }
  }
  if (!data_end) problem("no DataEnd");
  // Summary section.
  Cursor s{bytes, summary_start};
  std::map<uint8_t, std::pair<uint64_t, uint64_t>> groups;  // op -> (start, length), from the records
  uint8_t group_op = 0;
  while (!s.bad && s.at < summary_offset_start) {
    const size_t rec_at = s.at;
    const uint8_t op = s.Get<uint8_t>();
    const uint64_t len = s.Get<uint64_t>();
    const std::string body = s.Bytes(len);
    Cursor b{body, 0};
    ++f.summary_ops[op];
    if (op != group_op) groups[op].first = rec_at;
    groups[op].second = s.at - groups[op].first;
    group_op = op;
    if (op == 0x0B) {
      f.stats_messages = b.Get<uint64_t>();
      f.stats_schemas = b.Get<uint16_t>();
      f.stats_channels = b.Get<uint32_t>();
      b.Get<uint32_t>();
      b.Get<uint32_t>();
      f.stats_chunks = b.Get<uint32_t>();
      b.Get<uint64_t>();
      b.Get<uint64_t>();
      const std::string counts = b.Str();
      Cursor m{counts, 0};
      while (m.at < counts.size() && !m.bad) {
        const uint16_t ch = m.Get<uint16_t>();
        if (m.Get<uint64_t>() != counted[ch]) problem("statistics channel count mismatch");
      }
    } else if (op == 0x08) {
      ++f.chunk_indexes;
      b.Get<uint64_t>();
      b.Get<uint64_t>();
      const uint64_t chunk_start = b.Get<uint64_t>();
      const uint64_t chunk_length = b.Get<uint64_t>();
      if (chunk_start + chunk_length > bytes.size() || bytes[chunk_start] != 0x06 ||
          9 + LoadLittleEndian<uint64_t>(bytes.data() + chunk_start + 1) != chunk_length)
        problem("chunk index does not point at its chunk");
      const std::string map = b.Str();
      Cursor m{map, 0};
      std::vector<std::pair<uint16_t, uint64_t>> listed;
      while (m.at < map.size() && !m.bad) {
        const uint16_t ch = m.Get<uint16_t>();
        listed.emplace_back(ch, m.Get<uint64_t>());
      }
      if (listed != chunk_message_indexes[chunk_start]) problem("chunk index message offsets mismatch");
    }
  }
  // Summary offsets name each group's start and length.
  int offsets = 0;
  while (!s.bad && s.at < footer_at) {
    const uint8_t op = s.Get<uint8_t>();
    const uint64_t len = s.Get<uint64_t>();
    const std::string body = s.Bytes(len);
    Cursor b{body, 0};
    if (op != 0x0E) { problem("not a summary offset in the offset section"); continue; }
    ++offsets;
    const uint8_t g = b.Get<uint8_t>();
    const uint64_t start = b.Get<uint64_t>();
    const uint64_t length = b.Get<uint64_t>();
    if (!groups.count(g) || groups[g] != std::make_pair(start, length)) problem("summary offset mismatch");
  }
  if (offsets != static_cast<int>(groups.size())) problem("a summary group has no offset");
  if (f.stats_messages != f.messages.size()) problem("statistics message count mismatch");
  if (f.stats_chunks != static_cast<uint32_t>(f.chunks) || f.chunk_indexes != f.chunks)
    problem("chunk count mismatch");
  if (c.bad || s.bad) problem("truncated");
  return f;
}

}  // namespace scn::testing
