// The model-file reader (core/model/model_file.h) on arbitrary bytes: the
// container parser, then config parsing and tensor validation as LoadModel
// does. Every part of the file carries a CRC, which random mutation almost
// never gets right, so the first input byte picks one of two modes:
//   even: the bytes as they are (magic, truncation, CRC checks);
//   odd:  the header and metadata CRCs recomputed after mutation, so the
//         fuzzer reaches the size fields, the metadata and the directory.
// The re-sealing follows the fixed layout in docs/model_format.md: a 40-byte
// header ending in its CRC, then the metadata and its CRC.
#include <cstddef>
#include <cstdint>
#include <cstring>
#include <string>

#include "core/model/model_file.h"
#include "fuzz/fuzz_input.h"

namespace {

constexpr size_t kHeaderBytes = 40;
constexpr size_t kMetaBytesOffset = 24;

void PutCrc(std::string* bytes, size_t at, size_t from, size_t n) {
  const uint32_t crc = scn::Crc32(bytes->data() + from, n);
  std::memcpy(bytes->data() + at, &crc, 4);
}

void Reseal(std::string* bytes) {
  if (bytes->size() < kHeaderBytes) return;
  PutCrc(bytes, kHeaderBytes - 4, 0, kHeaderBytes - 4);
  uint64_t meta_bytes;
  std::memcpy(&meta_bytes, bytes->data() + kMetaBytesOffset, 8);
  if (meta_bytes > bytes->size() || bytes->size() - meta_bytes < kHeaderBytes + 4) return;
  PutCrc(bytes, kHeaderBytes + meta_bytes, kHeaderBytes, meta_bytes);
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
  // A file that parses must serialise back to the same bytes.
  scn::fuzz::Check(scn::SerializeModelFile(*file) == bytes, "parse/serialise round trip differs");
  (void)scn::LoadModelFromFile(*std::move(file), "fuzz.scnm");
  return 0;
}
