// Mesh loaders (core/geometry/mesh_io.h) on arbitrary bytes. One source,
// three targets: SCN_FUZZ_MESH_FORMAT picks the parser (0 OBJ, 1 STL, 2 PLY).
// A loaded mesh must be usable as it is: every face index names a vertex.
#include <cstddef>
#include <cstdint>

#include "core/geometry/mesh_io.h"
#include "fuzz/fuzz_input.h"

extern "C" int LLVMFuzzerTestOneInput(const uint8_t* data, size_t size) {
  const std::string bytes = scn::fuzz::AsString(data, size);
#if SCN_FUZZ_MESH_FORMAT == 0
  auto mesh = scn::ParseObj(bytes, "fuzz.obj");
#elif SCN_FUZZ_MESH_FORMAT == 1
  auto mesh = scn::ParseStl(bytes, "fuzz.stl");
#else
  auto mesh = scn::ParsePly(bytes, "fuzz.ply");
#endif
  if (!mesh.ok()) {
    scn::fuzz::Check(!mesh.status().message().empty(), "an error without a message");
    return 0;
  }
  const int64_t nv = mesh->num_vertices();
  for (int64_t f = 0; f < mesh->num_faces(); ++f)
    for (int k = 0; k < 3; ++k)
      scn::fuzz::Check(mesh->faces(f, k) >= 0 && mesh->faces(f, k) < nv,
                       "a face index outside the vertex list");
  return 0;
}
