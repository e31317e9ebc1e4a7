// STL reader (binary and ASCII) and binary writer (declared in
// core/geometry/mesh_io.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <limits>
#include <string>
#include <unordered_map>
#include <vector>

#include "absl/strings/match.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/string_view.h"
#include "core/common/byte_order.h"
#include "core/common/file_io.h"
#include "core/common/status.h"
#include "core/geometry/internal/mesh_formats.h"
#include "core/geometry/mesh_io.h"

namespace scn {
namespace {

using internal::AppendFan;
using internal::IsSpace;
using internal::kMaxVertices;
using internal::LineError;
using internal::MakeMesh;
using internal::OffsetError;
using internal::ParseDouble;
using internal::Quote;
using internal::Tokenizer;
using internal::ValidateForWrite;

constexpr int kStlHeaderBytes = 80;
constexpr int kStlPreambleBytes = 84;  // header + uint32 triangle count
constexpr int kStlTriangleBytes = 50;  // normal, 3 vertices (float32), uint16

// Welds exactly equal vertices (+0 and -0 are the same vertex).
class VertexWelder {
 public:
  void Reserve(size_t n) {
    index_.reserve(n);
    xyz_.reserve(3 * n);
  }
  // Index of the vertex, adding it if new; -1 when there are too many.
  int64_t Add(double x, double y, double z) {
    const Key key{Bits(x), Bits(y), Bits(z)};
    const auto it = index_.find(key);
    if (it != index_.end()) return it->second;
    const int64_t id = static_cast<int64_t>(xyz_.size() / 3);
    if (id >= kMaxVertices) return -1;
    index_.emplace(key, static_cast<int32_t>(id));
    xyz_.insert(xyz_.end(), {x + 0.0, y + 0.0, z + 0.0});
    return id;
  }
  const std::vector<double>& xyz() const { return xyz_; }

 private:
  struct Key {
    uint64_t x, y, z;
    bool operator==(const Key& o) const { return x == o.x && y == o.y && z == o.z; }
  };
  struct KeyHash {
    size_t operator()(const Key& k) const {
      uint64_t h = k.x * 0x9e3779b97f4a7c15ULL;
      h ^= (k.y + 0x632be59bd9b4e019ULL + (h << 6) + (h >> 2)) * 0xbf58476d1ce4e5b9ULL;
      h ^= (k.z + 0x8cb92ba72f3d8dd7ULL + (h << 6) + (h >> 2)) * 0x94d049bb133111ebULL;
      return static_cast<size_t>(h ^ (h >> 31));
    }
  };
  static uint64_t Bits(double v) {
    v += 0.0;  // -0 -> +0
    uint64_t b;
    std::memcpy(&b, &v, sizeof(b));
    return b;
  }
  std::unordered_map<Key, int32_t, KeyHash> index_;
  std::vector<double> xyz_;
};

absl::StatusOr<TriangleMesh> ParseBinaryStl(const std::string& data, const std::string& name,
                                            uint32_t n) {
  if (n == 0) return OffsetError(name, kStlHeaderBytes, "binary STL declares 0 triangles");
  VertexWelder welder;
  welder.Reserve(std::min<size_t>(3 * static_cast<size_t>(n), size_t{1} << 24));
  std::vector<int32_t> tris;
  tris.reserve(3 * static_cast<size_t>(n));  // n was checked against the file size
  for (uint32_t t = 0; t < n; ++t) {
    const size_t base = kStlPreambleBytes + static_cast<size_t>(t) * kStlTriangleBytes;
    for (int k = 0; k < 3; ++k) {
      const size_t off = base + 12 + 12 * k;
      double p[3];
      for (int c = 0; c < 3; ++c) {
        p[c] = LoadScalar<float>(data.data() + off + 4 * c, /*little_endian=*/true);
        if (!std::isfinite(p[c])) {
          return OffsetError(name, off + 4 * c,
                             absl::StrCat("non-finite vertex coordinate in triangle ", t));
        }
      }
      const int64_t id = welder.Add(p[0], p[1], p[2]);
      if (id < 0) return OffsetError(name, off, "too many vertices");
      tris.push_back(static_cast<int32_t>(id));
    }
  }
  return MakeMesh(welder.xyz(), tris);
}

// True for "solid ..." text: binary files often start with "solid" too, but
// they contain control bytes.
bool LooksLikeAsciiStl(absl::string_view data) {
  size_t i = 0;
  while (i < data.size() && IsSpace(data[i])) ++i;
  const absl::string_view rest = data.substr(i);
  if (!absl::StartsWithIgnoreCase(rest, "solid")) return false;
  if (rest.size() > 5 && !IsSpace(rest[5])) return false;
  for (const char c : data) {
    const unsigned char u = static_cast<unsigned char>(c);
    if (u < 0x20 && !IsSpace(c)) return false;
  }
  return true;
}

absl::StatusOr<TriangleMesh> ParseAsciiStl(const std::string& data, const std::string& name) {
  Tokenizer tz(data);
  absl::string_view tok;
  const auto expect = [&](absl::string_view word) -> absl::Status {
    if (!tz.Next(&tok)) {
      return LineError(name, tz.line(),
                       absl::StrCat("unexpected end of file, expected '", word, "'"));
    }
    if (!absl::EqualsIgnoreCase(tok, word)) {
      return LineError(name, tz.line(), absl::StrCat("expected '", word, "', found ", Quote(tok)));
    }
    return absl::OkStatus();
  };
  const auto number = [&](double* v, absl::string_view what) -> absl::Status {
    if (!tz.Next(&tok)) {
      return LineError(name, tz.line(), absl::StrCat("unexpected end of file in ", what));
    }
    if (!ParseDouble(tok, v)) {
      return LineError(name, tz.line(), absl::StrCat("bad number ", Quote(tok), " in ", what));
    }
    return absl::OkStatus();
  };

  SCN_RETURN_IF_ERROR(expect("solid"));
  tz.SkipRestOfLine();  // the solid's name
  VertexWelder welder;
  std::vector<int32_t> tris;
  std::vector<int64_t> poly;
  while (true) {
    if (!tz.Next(&tok)) {
      return LineError(name, tz.line(), "unexpected end of file, expected 'facet' or 'endsolid'");
    }
    if (absl::EqualsIgnoreCase(tok, "endsolid")) {
      tz.SkipRestOfLine();
      if (!tz.Next(&tok)) break;
      if (!absl::EqualsIgnoreCase(tok, "solid")) {
        return LineError(name, tz.line(),
                         absl::StrCat("expected 'solid' or end of file after "
                                      "'endsolid', found ",
                                      Quote(tok)));
      }
      tz.SkipRestOfLine();
      continue;
    }
    if (!absl::EqualsIgnoreCase(tok, "facet")) {
      return LineError(name, tz.line(),
                       absl::StrCat("expected 'facet' or 'endsolid', found ", Quote(tok)));
    }
    SCN_RETURN_IF_ERROR(expect("normal"));
    double normal[3];  // recomputed from the vertices by whoever needs it
    for (double& c : normal) SCN_RETURN_IF_ERROR(number(&c, "facet normal"));
    SCN_RETURN_IF_ERROR(expect("outer"));
    SCN_RETURN_IF_ERROR(expect("loop"));
    poly.clear();
    while (true) {
      if (!tz.Next(&tok)) {
        return LineError(name, tz.line(), "unexpected end of file, expected 'vertex' or 'endloop'");
      }
      if (absl::EqualsIgnoreCase(tok, "endloop")) break;
      if (!absl::EqualsIgnoreCase(tok, "vertex")) {
        return LineError(name, tz.line(),
                         absl::StrCat("expected 'vertex' or 'endloop', found ", Quote(tok)));
      }
      double p[3];
      for (double& c : p) {
        SCN_RETURN_IF_ERROR(number(&c, "vertex"));
        if (!std::isfinite(c)) {
          return LineError(name, tz.line(),
                           absl::StrCat("non-finite vertex coordinate ", Quote(tok)));
        }
      }
      const int64_t id = welder.Add(p[0], p[1], p[2]);
      if (id < 0) return LineError(name, tz.line(), "too many vertices");
      poly.push_back(id);
    }
    if (poly.size() < 3) {
      return LineError(name, tz.line(),
                       absl::StrCat("facet has ", poly.size(), " vertices (need at least 3)"));
    }
    SCN_RETURN_IF_ERROR(expect("endfacet"));
    AppendFan(poly, &tris);
  }
  if (tris.empty()) return LineError(name, tz.line(), "STL has no facets");
  return MakeMesh(welder.xyz(), tris);
}

}  // namespace

absl::StatusOr<TriangleMesh> ParseStl(const std::string& data, const std::string& name) {
  if (data.empty()) return OffsetError(name, 0, "empty file");
  uint32_t n = 0;
  uint64_t expected = 0;
  if (data.size() >= kStlPreambleBytes) {
    n = LoadScalar<uint32_t>(data.data() + kStlHeaderBytes, /*little_endian=*/true);
    expected = kStlPreambleBytes + uint64_t{kStlTriangleBytes} * n;
    if (expected == data.size()) return ParseBinaryStl(data, name, n);
  }
  if (LooksLikeAsciiStl(data)) return ParseAsciiStl(data, name);
  if (data.size() < kStlPreambleBytes) {
    return OffsetError(name, data.size(),
                       absl::StrCat("neither ASCII STL nor binary STL (", data.size(),
                                    " bytes, a binary STL needs at least 84)"));
  }
  if (data.size() < expected) {
    return OffsetError(
        name, data.size(),
        absl::StrCat("truncated binary STL: header declares ", n, " triangles (", expected,
                     " bytes) but the file ends after ", data.size(), " bytes"));
  }
  return OffsetError(name, expected,
                     absl::StrCat("binary STL has ", data.size() - expected, " bytes after the ", n,
                                  " triangles its header declares"));
}

absl::StatusOr<TriangleMesh> LoadStl(const std::string& path) {
  SCN_ASSIGN_OR_RETURN(const std::string data, ReadFile(path));
  return ParseStl(data, path);
}

absl::Status SaveBinaryStl(const std::string& path, const TriangleMesh& mesh) {
  SCN_RETURN_IF_ERROR(ValidateForWrite(path, mesh));
  if (mesh.num_faces() > std::numeric_limits<uint32_t>::max()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": too many faces for binary STL"));
  }
  if (!mesh.vertices.cast<float>().allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": vertices exceed the float32 range"));
  }
  // The header must not start with "solid": some readers take that as ASCII.
  std::string out(kStlHeaderBytes, ' ');
  const absl::string_view tag = "binary STL written by scenecollisionnet";
  out.replace(0, tag.size(), tag.data(), tag.size());
  out.reserve(kStlPreambleBytes + kStlTriangleBytes * mesh.num_faces());
  AppendLittleEndian<uint32_t>(&out, static_cast<uint32_t>(mesh.num_faces()));
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Vec3 b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Vec3 c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    Vec3 n = (b - a).cross(c - a);
    const double len = n.norm();
    n = len > 0 && std::isfinite(len) ? Vec3(n / len) : Vec3::Zero();
    for (int k = 0; k < 3; ++k) AppendLittleEndian<float>(&out, static_cast<float>(n[k]));
    for (const Vec3* p : {&a, &b, &c}) {
      for (int k = 0; k < 3; ++k) AppendLittleEndian<float>(&out, static_cast<float>((*p)[k]));
    }
    AppendLittleEndian<uint16_t>(&out, 0);
  }
  return WriteFile(path, out);
}

}  // namespace scn
