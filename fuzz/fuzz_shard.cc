// Dataset shards (core/world/dataset.h) on arbitrary bytes: ShardReader::Open
// validates the header, index and footer, then every pair is read
// (zstd-decompressed and decoded), as training does.
#include <cstddef>
#include <cstdint>

#include "core/world/dataset.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string path = scn::fuzz::WriteInputFile(data, size, ".scnd");
  auto reader = scn::ShardReader::Open(path);
  if (!reader.ok()) return 0;
  for (size_t i = 0; i < (*reader)->num_pairs(); ++i) (void)(*reader)->Read(i);
  scn::fuzz::Check(!(*reader)->Read((*reader)->num_pairs()).ok(), "a pair past the end");
  return 0;
}
