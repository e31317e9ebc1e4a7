// The model-file reader (core/model/model_file.h) on arbitrary bytes: the
// container parser, then config parsing and tensor validation as LoadModel
// does. Every part of the file carries a CRC, which random mutation almost
// never gets right, so the first input byte picks one of two modes:
//   even: the bytes as they are (magic, truncation, CRC checks);
//   odd:  the header and metadata CRCs recomputed after mutation, so the
//         fuzzer reaches the size fields, the metadata and the directory.
// The re-sealing follows the layout in docs/model_format.md: a 40-byte
// header ending in its CRC, the metadata and its CRC, the tensor directory
// (each entry with its data's CRC) and the directory's CRC.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>
#include <vector>

#include "core/model/model_file.h"
#include "fuzz/fuzz_input.h"

namespace {

constexpr size_t kHeaderBytes = 40;
constexpr size_t kMetaBytesOffset = 24;

void PutCrc(std::string* bytes, size_t at, size_t from, size_t n) {
  const uint32_t crc = scn::Crc32(bytes->data() + from, n);
  std::memcpy(bytes->data() + at, &crc, 4);
}

// Reads a little-endian value at *pos if it fits; advances *pos.
template <typename T>
bool Take(const std::string& bytes, size_t* pos, T* v) {
  if (bytes.size() < sizeof(T) || *pos > bytes.size() - sizeof(T)) return false;
  std::memcpy(v, bytes.data() + *pos, sizeof(T));
  *pos += sizeof(T);
  return true;
}

// Recomputes every CRC the layout lets us find, stopping where the mutated
// structure no longer makes sense (the reader then refuses it anyway).
void Reseal(std::string* bytes) {
  if (bytes->size() < kHeaderBytes) return;
  PutCrc(bytes, kHeaderBytes - 4, 0, kHeaderBytes - 4);
  uint32_t num_tensors;
  uint64_t meta_bytes;
  std::memcpy(&num_tensors, bytes->data() + 12, 4);
  std::memcpy(&meta_bytes, bytes->data() + kMetaBytesOffset, 8);
  if (meta_bytes > bytes->size() || bytes->size() - meta_bytes < kHeaderBytes + 4) return;
  PutCrc(bytes, kHeaderBytes + meta_bytes, kHeaderBytes, meta_bytes);
  // Directory entries: name length, name, dtype, rank, dims, offset,
  // byte count, CRC; then the directory CRC.
  const size_t dir_start = kHeaderBytes + meta_bytes + 4;
  size_t pos = dir_start;
  struct Data {
    uint64_t offset, nbytes;
    size_t crc_at;
  };
  std::vector<Data> data;
  for (uint32_t i = 0; i < num_tensors && i < 4096; ++i) {
    uint32_t name_len, dtype, rank;
    if (!Take(*bytes, &pos, &name_len) || name_len > bytes->size() - pos) return;
    pos += name_len;
    if (!Take(*bytes, &pos, &dtype) || !Take(*bytes, &pos, &rank) || rank > 16) return;
    uint64_t v;
    for (uint32_t k = 0; k < rank; ++k)
      if (!Take(*bytes, &pos, &v)) return;
    Data d;
    if (!Take(*bytes, &pos, &d.offset) || !Take(*bytes, &pos, &d.nbytes)) return;
    d.crc_at = pos;
    uint32_t crc;
    if (!Take(*bytes, &pos, &crc)) return;
    data.push_back(d);
  }
  if (pos > bytes->size() - 4) return;
  for (const Data& d : data)
    if (d.offset <= bytes->size() && d.nbytes <= bytes->size() - d.offset)
      PutCrc(bytes, d.crc_at, d.offset, d.nbytes);
  PutCrc(bytes, pos, dir_start, pos - dir_start);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  if (size == 0) return 0;
  std::string bytes = scn::fuzz::AsString(data + 1, size - 1);
  if (data[0] & 1) Reseal(&bytes);
  auto file = scn::ParseModelFile(bytes, "fuzz.scnm");
  if (!file.ok()) return 0;
  for (const scn::NamedTensor& t : file->tensors) {
    int64_t numel = 1;
    for (int64_t d : t.shape) numel *= d;
    scn::fuzz::Check(numel == static_cast<int64_t>(t.data.size()), "tensor size != its shape");
  }
  // What was parsed must survive a write and a read unchanged. (Not the
  // same bytes: the reader accepts any tensor order and placement.)
  auto again = scn::ParseModelFile(scn::SerializeModelFile(*file), "rewritten");
  scn::fuzz::Check(again.ok(), "a parsed model file that does not read back");
  scn::fuzz::Check(again->metadata_json == file->metadata_json &&
                       again->tensors.size() == file->tensors.size(),
                   "metadata or tensor count changed in a round trip");
  for (size_t i = 0; i < file->tensors.size(); ++i) {
    const scn::NamedTensor &a = file->tensors[i], &b = again->tensors[i];
    scn::fuzz::Check(a.name == b.name && a.shape == b.shape &&
                         (a.data.empty() ||
                          std::memcmp(a.data.data(), b.data.data(), a.data.size() * 4) == 0),
                     "a tensor changed in a round trip");
  }
  (void)scn::LoadModelFromFile(*std::move(file), "fuzz.scnm");
  return 0;
}
