// The format-dispatching loader. Each format's readers and writers live in
// internal/obj_io.cc, internal/stl_io.cc and internal/ply_io.cc, on the
// shared parsing pieces of internal/mesh_formats.h.
#include "core/geometry/mesh_io.h"

#include <string>

#include "absl/strings/ascii.h"
#include "absl/strings/str_cat.h"
#include "core/geometry/internal/mesh_formats.h"

namespace scn {
namespace {

std::string LowerExtension(const std::string& path) {
  const size_t slash = path.find_last_of('/');
  const size_t dot = path.find_last_of('.');
  if (dot == std::string::npos || (slash != std::string::npos && dot < slash)) return "";
  return absl::AsciiStrToLower(path.substr(dot));
}

}  // namespace

absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path) {
  const std::string ext = LowerExtension(path);
  if (ext == ".obj") return LoadObj(path);
  if (ext == ".stl") return LoadStl(path);
  if (ext == ".ply") return LoadPly(path);
  return absl::InvalidArgumentError(absl::StrCat(
      path, ": unknown mesh format ", internal::Quote(ext), " (expected .obj, .stl or .ply)"));
}

}  // namespace scn
