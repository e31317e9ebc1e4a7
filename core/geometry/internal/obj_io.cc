// OBJ reader and writer (declared in core/geometry/mesh_io.h).
#include <charconv>
#include <cmath>
#include <cstdint>
#include <string>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "core/common/file_io.h"
#include "core/common/status.h"
#include "core/geometry/internal/mesh_formats.h"
#include "core/geometry/mesh_io.h"

namespace scn {
namespace {

using internal::AppendFan;
using internal::kMaxVertices;
using internal::LineError;
using internal::LineReader;
using internal::MakeMesh;
using internal::NextToken;
using internal::OffsetError;
using internal::ParseDouble;
using internal::ParseInt64;
using internal::Quote;
using internal::ValidateForWrite;

// Shortest text that reads back to the same double.
void AppendDouble(std::string* out, double v) {
  char buf[32];
  const auto res = std::to_chars(buf, buf + sizeof(buf), v);
  out->append(buf, res.ptr);
}

}  // namespace

absl::StatusOr<TriangleMesh> ParseObj(const std::string& data, const std::string& name) {
  if (data.empty()) return OffsetError(name, 0, "empty file");
  std::vector<double> xyz;
  std::vector<int32_t> tris;
  std::vector<int64_t> poly;
  // Positive indices may refer to vertices defined later in the file; the
  // largest one is checked at the end.
  int64_t max_index = -1;
  int64_t max_index_line = 0;
  LineReader lines(data);
  absl::string_view line;
  while (lines.Next(&line)) {
    const int64_t ln = lines.line();
    const size_t hash = line.find('#');
    if (hash != absl::string_view::npos) line = line.substr(0, hash);
    absl::string_view rest = line;
    const absl::string_view key = NextToken(&rest);
    if (key == "v") {
      double p[3];
      for (double& c : p) {
        const absl::string_view tok = NextToken(&rest);
        if (tok.empty()) return LineError(name, ln, "vertex record needs 3 coordinates");
        if (!ParseDouble(tok, &c)) {
          return LineError(name, ln, absl::StrCat("bad number ", Quote(tok), " in vertex record"));
        }
        if (!std::isfinite(c)) {
          return LineError(name, ln, absl::StrCat("non-finite vertex coordinate ", Quote(tok)));
        }
      }
      if (static_cast<int64_t>(xyz.size() / 3) >= kMaxVertices) {
        return LineError(name, ln, "too many vertices");
      }
      xyz.insert(xyz.end(), p, p + 3);
    } else if (key == "f") {
      const int64_t nv = static_cast<int64_t>(xyz.size() / 3);
      poly.clear();
      for (absl::string_view tok = NextToken(&rest); !tok.empty(); tok = NextToken(&rest)) {
        const absl::string_view idx_tok = tok.substr(0, tok.find('/'));
        int64_t idx = 0;
        if (!ParseInt64(idx_tok, &idx)) {
          return LineError(name, ln,
                           absl::StrCat("bad vertex index ", Quote(tok), " in face record"));
        }
        if (idx == 0)
          return LineError(name, ln, "vertex index 0 in face record (OBJ counts from 1)");
        if (idx < 0) {
          if (-idx > nv) {
            return LineError(name, ln,
                             absl::StrCat("relative vertex index ", idx,
                                          " refers before "
                                          "the first vertex (",
                                          nv, " defined so far)"));
          }
          idx += nv;
        } else {
          idx -= 1;
          if (idx >= kMaxVertices) {
            return LineError(name, ln, absl::StrCat("vertex index ", idx + 1, " out of range"));
          }
          if (idx > max_index) {
            max_index = idx;
            max_index_line = ln;
          }
        }
        poly.push_back(idx);
      }
      if (poly.size() < 3) {
        return LineError(
            name, ln, absl::StrCat("face record has ", poly.size(), " vertices (need at least 3)"));
      }
      AppendFan(poly, &tris);
    }
    // vt, vn, o, g, s, usemtl, mtllib, l, p, ...: not needed.
  }
  const int64_t nv = static_cast<int64_t>(xyz.size() / 3);
  if (max_index >= nv) {
    return LineError(
        name, max_index_line,
        absl::StrCat("face vertex index ", max_index + 1, " out of range (", nv, " vertices)"));
  }
  if (tris.empty()) return LineError(name, lines.line(), "end of file reached with no faces");
  return MakeMesh(xyz, tris);
}

absl::StatusOr<TriangleMesh> LoadObj(const std::string& path) {
  SCN_ASSIGN_OR_RETURN(const std::string data, ReadFile(path));
  return ParseObj(data, path);
}

absl::Status SaveObj(const std::string& path, const TriangleMesh& mesh) {
  SCN_RETURN_IF_ERROR(ValidateForWrite(path, mesh));
  std::string out = "# written by scenecollisionnet\n";
  out.reserve(out.size() + mesh.num_vertices() * 64 + mesh.num_faces() * 32);
  for (int64_t i = 0; i < mesh.num_vertices(); ++i) {
    out += "v";
    for (int c = 0; c < 3; ++c) {
      out += ' ';
      AppendDouble(&out, mesh.vertices(i, c));
    }
    out += '\n';
  }
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    absl::StrAppend(&out, "f ", mesh.faces(f, 0) + 1, " ", mesh.faces(f, 1) + 1, " ",
                    mesh.faces(f, 2) + 1, "\n");
  }
  return WriteFile(path, out);
}

}  // namespace scn
