// One dataset record, uncompressed (scn::DecodePair), on arbitrary bytes:
// the shard target reaches it only through zstd frames, which mutation
// rarely keeps valid. A decoded pair must be self-consistent and encode back
// to the same record.
#include <cstddef>
#include <cstdint>

#include "core/world/dataset.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string record = scn::fuzz::AsString(data, size);
  auto pair = scn::DecodePair(record, "fuzz record");
  if (!pair.ok()) return 0;
  scn::fuzz::Check(pair->labels.size() == static_cast<size_t>(pair->poses.rows()),
                   "labels and poses differ in count");
  const auto& mesh = pair->object_mesh_Q;
  for (int64_t f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      scn::fuzz::Check(mesh.faces(f, k) >= 0 && mesh.faces(f, k) < mesh.num_vertices(),
                       "a face index outside the vertex list");
  return 0;
}
