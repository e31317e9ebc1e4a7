#include "core/geometry/internal/mesh_formats.h"

#include <charconv>

#include "absl/strings/escaping.h"
#include "absl/strings/str_cat.h"

namespace scn::internal {
namespace {

using VertexMatrix = Eigen::Matrix<double, Eigen::Dynamic, 3, Eigen::RowMajor>;
using FaceMatrix = Eigen::Matrix<int32_t, Eigen::Dynamic, 3, Eigen::RowMajor>;

}  // namespace

std::string Quote(absl::string_view token) {
  constexpr size_t kMax = 32;
  std::string s = absl::CHexEscape(token.substr(0, kMax));
  if (token.size() > kMax) s += "...";
  return absl::StrCat("'", s, "'");
}

absl::Status LineError(const std::string& name, int64_t line, absl::string_view reason) {
  return absl::InvalidArgumentError(absl::StrCat(name, ": line ", line, ": ", reason));
}

absl::Status OffsetError(const std::string& name, uint64_t offset, absl::string_view reason) {
  return absl::InvalidArgumentError(absl::StrCat(name, ": byte offset ", offset, ": ", reason));
}

bool ParseDouble(absl::string_view tok, double* out) {
  if (tok.size() > 1 && tok[0] == '+' && tok[1] != '-' && tok[1] != '+') tok.remove_prefix(1);
  const char* end = tok.data() + tok.size();
  const auto [ptr, ec] = std::from_chars(tok.data(), end, *out);
  return ec == std::errc() && ptr == end && !tok.empty();
}

bool ParseInt64(absl::string_view tok, int64_t* out) {
  if (tok.size() > 1 && tok[0] == '+' && tok[1] != '-' && tok[1] != '+') tok.remove_prefix(1);
  const char* end = tok.data() + tok.size();
  const auto [ptr, ec] = std::from_chars(tok.data(), end, *out);
  return ec == std::errc() && ptr == end && !tok.empty();
}

bool ParseUint64(absl::string_view tok, uint64_t* out) {
  const char* end = tok.data() + tok.size();
  const auto [ptr, ec] = std::from_chars(tok.data(), end, *out);
  return ec == std::errc() && ptr == end && !tok.empty();
}

TriangleMesh MakeMesh(const std::vector<double>& xyz, const std::vector<int32_t>& tris) {
  TriangleMesh mesh;
  const int64_t nv = static_cast<int64_t>(xyz.size() / 3);
  const int64_t nf = static_cast<int64_t>(tris.size() / 3);
  mesh.vertices = Eigen::Map<const VertexMatrix>(xyz.data(), nv, 3);
  mesh.faces = Eigen::Map<const FaceMatrix>(tris.data(), nf, 3);
  return mesh;
}

void AppendFan(const std::vector<int64_t>& poly, std::vector<int32_t>* tris) {
  for (size_t i = 1; i + 1 < poly.size(); ++i) {
    tris->push_back(static_cast<int32_t>(poly[0]));
    tris->push_back(static_cast<int32_t>(poly[i]));
    tris->push_back(static_cast<int32_t>(poly[i + 1]));
  }
}

absl::Status ValidateForWrite(const std::string& path, const TriangleMesh& mesh) {
  if (mesh.num_faces() == 0)
    return absl::InvalidArgumentError(absl::StrCat(path, ": mesh has no faces"));
  if (!mesh.vertices.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": mesh has NaN or infinite vertices"));
  }
  const int64_t nv = mesh.num_vertices();
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int64_t v = mesh.faces(f, k);
      if (v < 0 || v >= nv) {
        return absl::InvalidArgumentError(absl::StrCat(path, ": face ", f, " has vertex index ", v,
                                                       " out of range [0, ", nv, ")"));
      }
    }
  }
  return absl::OkStatus();
}

}  // namespace scn::internal
