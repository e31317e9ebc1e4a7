// PLY mesh and point-cloud readers and writers (declared in
// core/geometry/mesh_io.h).
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <set>
#include <string>
#include <utility>
#include <vector>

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
using internal::kMaxVertices;
using internal::LineError;
using internal::LineReader;
using internal::MakeMesh;
using internal::NextToken;
using internal::OffsetError;
using internal::ParseDouble;
using internal::ParseInt64;
using internal::ParseUint64;
using internal::Quote;
using internal::Tokenizer;
using internal::ValidateForWrite;

enum class PlyType { kInt8, kUint8, kInt16, kUint16, kInt32, kUint32, kFloat32, kFloat64 };

bool ParsePlyType(absl::string_view s, PlyType* t) {
  static const std::pair<const char*, PlyType> kNames[] = {
      {"char", PlyType::kInt8},      {"int8", PlyType::kInt8},       {"uchar", PlyType::kUint8},
      {"uint8", PlyType::kUint8},    {"short", PlyType::kInt16},     {"int16", PlyType::kInt16},
      {"ushort", PlyType::kUint16},  {"uint16", PlyType::kUint16},   {"int", PlyType::kInt32},
      {"int32", PlyType::kInt32},    {"uint", PlyType::kUint32},     {"uint32", PlyType::kUint32},
      {"float", PlyType::kFloat32},  {"float32", PlyType::kFloat32}, {"double", PlyType::kFloat64},
      {"float64", PlyType::kFloat64}};
  for (const auto& [n, type] : kNames) {
    if (s == n) {
      *t = type;
      return true;
    }
  }
  return false;
}

size_t PlyTypeSize(PlyType t) {
  switch (t) {
    case PlyType::kInt8:
    case PlyType::kUint8:
      return 1;
    case PlyType::kInt16:
    case PlyType::kUint16:
      return 2;
    case PlyType::kInt32:
    case PlyType::kUint32:
    case PlyType::kFloat32:
      return 4;
    case PlyType::kFloat64:
      return 8;
  }
  return 8;
}

bool IsIntegerType(PlyType t) { return t != PlyType::kFloat32 && t != PlyType::kFloat64; }

void IntegerRange(PlyType t, int64_t* lo, int64_t* hi) {
  switch (t) {
    case PlyType::kInt8:
      *lo = -128;
      *hi = 127;
      return;
    case PlyType::kUint8:
      *lo = 0;
      *hi = 255;
      return;
    case PlyType::kInt16:
      *lo = -32768;
      *hi = 32767;
      return;
    case PlyType::kUint16:
      *lo = 0;
      *hi = 65535;
      return;
    case PlyType::kInt32:
      *lo = std::numeric_limits<int32_t>::min();
      *hi = std::numeric_limits<int32_t>::max();
      return;
    case PlyType::kUint32:
      *lo = 0;
      *hi = std::numeric_limits<uint32_t>::max();
      return;
    default:
      *lo = std::numeric_limits<int64_t>::min();
      *hi = std::numeric_limits<int64_t>::max();
      return;
  }
}

enum class PlyFormat { kAscii, kBinaryLittleEndian, kBinaryBigEndian };

struct PlyProperty {
  std::string name;
  bool is_list = false;
  PlyType count_type = PlyType::kUint8;  // lists only
  PlyType type = PlyType::kFloat32;      // the scalar, or the list's items
};

struct PlyElement {
  std::string name;
  uint64_t count = 0;
  int64_t line = 0;  // header line that declares it
  std::vector<PlyProperty> props;
};

struct PlyHeader {
  PlyFormat format = PlyFormat::kAscii;
  std::vector<PlyElement> elements;
  size_t body_offset = 0;
  int64_t body_line = 1;  // line number of the first body line (ascii)
};

absl::StatusOr<PlyHeader> ParsePlyHeader(const std::string& data, const std::string& name) {
  PlyHeader header;
  LineReader lines(data);
  absl::string_view line;
  if (!lines.Next(&line) || line != "ply") {
    return LineError(name, 1, "not a PLY file (first line is not 'ply')");
  }
  bool have_format = false;
  bool ended = false;
  std::set<std::string> element_names;
  while (lines.Next(&line)) {
    const int64_t ln = lines.line();
    absl::string_view rest = line;
    const absl::string_view key = NextToken(&rest);
    if (key.empty() || key == "comment" || key == "obj_info") continue;
    if (key == "end_header") {
      ended = true;
      break;
    }
    if (key == "format") {
      const absl::string_view fmt = NextToken(&rest);
      const absl::string_view version = NextToken(&rest);
      if (have_format) return LineError(name, ln, "duplicate 'format' line");
      if (fmt == "ascii") {
        header.format = PlyFormat::kAscii;
      } else if (fmt == "binary_little_endian") {
        header.format = PlyFormat::kBinaryLittleEndian;
      } else if (fmt == "binary_big_endian") {
        header.format = PlyFormat::kBinaryBigEndian;
      } else {
        return LineError(name, ln, absl::StrCat("unknown PLY format ", Quote(fmt)));
      }
      if (version != "1.0" && version != "1") {
        return LineError(name, ln, absl::StrCat("unsupported PLY version ", Quote(version)));
      }
      have_format = true;
    } else if (key == "element") {
      PlyElement el;
      el.name = std::string(NextToken(&rest));
      const absl::string_view count = NextToken(&rest);
      el.line = ln;
      if (el.name.empty() || !ParseUint64(count, &el.count)) {
        return LineError(name, ln, absl::StrCat("bad element line ", Quote(line)));
      }
      if (!element_names.insert(el.name).second) {
        return LineError(name, ln, absl::StrCat("duplicate element ", Quote(el.name)));
      }
      header.elements.push_back(std::move(el));
    } else if (key == "property") {
      if (header.elements.empty()) return LineError(name, ln, "property before any element");
      PlyProperty prop;
      absl::string_view type = NextToken(&rest);
      if (type == "list") {
        prop.is_list = true;
        const absl::string_view count_type = NextToken(&rest);
        if (!ParsePlyType(count_type, &prop.count_type) || !IsIntegerType(prop.count_type)) {
          return LineError(name, ln, absl::StrCat("bad list count type ", Quote(count_type)));
        }
        type = NextToken(&rest);
      }
      if (!ParsePlyType(type, &prop.type)) {
        return LineError(name, ln, absl::StrCat("unknown property type ", Quote(type)));
      }
      prop.name = std::string(NextToken(&rest));
      if (prop.name.empty()) return LineError(name, ln, "property has no name");
      header.elements.back().props.push_back(std::move(prop));
    } else {
      return LineError(name, ln, absl::StrCat("unknown header keyword ", Quote(key)));
    }
  }
  if (!ended) return LineError(name, lines.line(), "header has no 'end_header' line");
  if (!have_format) return LineError(name, lines.line(), "header has no 'format' line");
  header.body_offset = lines.pos();
  header.body_line = lines.line() + 1;

  // Every row needs at least this many bytes (binary: the scalars and list
  // counts; ascii: one character and a separator per value). Checking the
  // declared counts against the body size catches headers that lie before
  // anything is sized by them.
  const bool ascii = header.format == PlyFormat::kAscii;
  const uint64_t body = data.size() - header.body_offset;
  uint64_t needed = 0;
  for (const PlyElement& el : header.elements) {
    uint64_t row = 0;
    for (const PlyProperty& p : el.props) {
      row += ascii ? 2 : PlyTypeSize(p.is_list ? p.count_type : p.type);
    }
    if (el.count == 0) continue;
    if (row == 0) {
      return LineError(name, el.line,
                       absl::StrCat("element ", Quote(el.name), " has rows but no properties"));
    }
    const uint64_t budget = body + 1 - std::min(needed, body + 1);  // +1: last separator optional
    if (el.count > budget / row) {
      return LineError(
          name, el.line,
          absl::StrCat("element ", Quote(el.name), " declares ", el.count, " rows of at least ",
                       row, " bytes but only ", budget, " bytes of data remain"));
    }
    needed += el.count * row;
  }
  return header;
}

// Reads PLY values from a binary body; errors name the byte offset.
class PlyBinaryReader {
 public:
  PlyBinaryReader(const std::string& data, size_t offset, bool little_endian,
                  const std::string& name)
      : data_(data), pos_(offset), little_endian_(little_endian), name_(name) {}

  absl::Status ReadDouble(PlyType t, double* v) {
    SCN_RETURN_IF_ERROR(Need(PlyTypeSize(t)));
    const char* p = data_.data() + pos_;
    start_ = pos_;
    pos_ += PlyTypeSize(t);
    switch (t) {
      case PlyType::kFloat32:
        *v = LoadScalar<float>(p, little_endian_);
        break;
      case PlyType::kFloat64:
        *v = LoadScalar<double>(p, little_endian_);
        break;
      default: {
        int64_t i = 0;
        Integer(t, p, &i);
        *v = static_cast<double>(i);
      }
    }
    return absl::OkStatus();
  }

  absl::Status ReadInt(PlyType t, int64_t* v) {
    SCN_RETURN_IF_ERROR(Need(PlyTypeSize(t)));
    start_ = pos_;
    Integer(t, data_.data() + pos_, v);
    pos_ += PlyTypeSize(t);
    return absl::OkStatus();
  }

  absl::Status Skip(PlyType t, uint64_t n = 1) {
    if (n > remaining() / PlyTypeSize(t)) {
      return Error(absl::StrCat("truncated: ", n, " values of ", PlyTypeSize(t),
                                " bytes do not fit in the ", remaining(), " bytes left"));
    }
    start_ = pos_;
    pos_ += n * PlyTypeSize(t);
    return absl::OkStatus();
  }

  uint64_t remaining() const { return data_.size() - pos_; }
  // Location of the last value read, for deferred errors.
  uint64_t location() const { return start_; }
  absl::Status ErrorAt(uint64_t loc, absl::string_view reason) const {
    return OffsetError(name_, loc, reason);
  }
  absl::Status Error(absl::string_view reason) const { return ErrorAt(pos_, reason); }
  // Minimum bytes one list item takes.
  static uint64_t MinBytes(PlyType t) { return PlyTypeSize(t); }

 private:
  absl::Status Need(size_t n) const {
    if (remaining() < n) return Error("unexpected end of file (truncated PLY body)");
    return absl::OkStatus();
  }
  void Integer(PlyType t, const char* p, int64_t* v) const {
    switch (t) {
      case PlyType::kInt8:
        *v = LoadScalar<int8_t>(p, little_endian_);
        break;
      case PlyType::kUint8:
        *v = LoadScalar<uint8_t>(p, little_endian_);
        break;
      case PlyType::kInt16:
        *v = LoadScalar<int16_t>(p, little_endian_);
        break;
      case PlyType::kUint16:
        *v = LoadScalar<uint16_t>(p, little_endian_);
        break;
      case PlyType::kInt32:
        *v = LoadScalar<int32_t>(p, little_endian_);
        break;
      case PlyType::kUint32:
        *v = LoadScalar<uint32_t>(p, little_endian_);
        break;
      default:
        *v = 0;
        break;  // float counts are rejected by the header parser
    }
  }

  const std::string& data_;
  size_t pos_;
  size_t start_ = 0;
  bool little_endian_;
  const std::string& name_;
};

// Reads PLY values from an ascii body; errors name the line.
class PlyAsciiReader {
 public:
  PlyAsciiReader(const std::string& data, size_t offset, int64_t line, const std::string& name)
      : tz_(data, offset, line), name_(name) {}

  absl::Status ReadDouble(PlyType t, double* v) {
    SCN_RETURN_IF_ERROR(Token());
    if (!ParseDouble(tok_, v)) return Error(absl::StrCat("bad number ", Quote(tok_)));
    if (IsIntegerType(t)) {
      int64_t i;
      if (!ParseInt64(tok_, &i)) return Error(absl::StrCat("bad integer ", Quote(tok_)));
    }
    return absl::OkStatus();
  }

  absl::Status ReadInt(PlyType t, int64_t* v) {
    SCN_RETURN_IF_ERROR(Token());
    if (!ParseInt64(tok_, v)) return Error(absl::StrCat("bad integer ", Quote(tok_)));
    int64_t lo, hi;
    IntegerRange(t, &lo, &hi);
    if (*v < lo || *v > hi) return Error(absl::StrCat("integer ", *v, " out of range of its type"));
    return absl::OkStatus();
  }

  absl::Status Skip(PlyType t, uint64_t n = 1) {
    double v;
    for (uint64_t i = 0; i < n; ++i) SCN_RETURN_IF_ERROR(ReadDouble(t, &v));
    return absl::OkStatus();
  }

  uint64_t remaining() const { return tz_.remaining(); }
  uint64_t location() const { return static_cast<uint64_t>(tz_.line()); }
  absl::Status ErrorAt(uint64_t loc, absl::string_view reason) const {
    return LineError(name_, static_cast<int64_t>(loc), reason);
  }
  absl::Status Error(absl::string_view reason) const { return ErrorAt(location(), reason); }
  // "1 " is the shortest list item.
  static uint64_t MinBytes(PlyType) { return 2; }

 private:
  absl::Status Token() {
    if (!tz_.Next(&tok_)) return Error("unexpected end of file (truncated PLY body)");
    return absl::OkStatus();
  }

  Tokenizer tz_;
  absl::string_view tok_;
  const std::string& name_;
};

struct PlyData {
  std::vector<double> xyz;
  std::vector<int32_t> tris;
  bool has_faces = false;
};

template <typename Reader>
absl::Status ReadPlyBody(const PlyHeader& header, bool want_faces, Reader* reader, PlyData* out) {
  // Largest face index seen and where, checked once the vertex count is known
  // (the face element may come first).
  int64_t max_index = -1;
  uint64_t max_index_loc = 0;
  std::vector<int64_t> poly;
  bool have_vertices = false;
  for (const PlyElement& el : header.elements) {
    const bool is_vertex = el.name == "vertex";
    const bool is_face = want_faces && el.name == "face";
    int xyz_prop[3] = {-1, -1, -1};
    int index_prop = -1;
    if (is_vertex) {
      static const char* kAxes[3] = {"x", "y", "z"};
      for (int a = 0; a < 3; ++a) {
        for (size_t p = 0; p < el.props.size(); ++p) {
          if (el.props[p].name == kAxes[a] && !el.props[p].is_list)
            xyz_prop[a] = static_cast<int>(p);
        }
        SCN_CHECK(xyz_prop[a] >= 0);  // ParsePlyData checked the header
      }
      if (el.count > static_cast<uint64_t>(kMaxVertices)) {
        return reader->Error(absl::StrCat("too many vertices: ", el.count));
      }
      out->xyz.reserve(3 * el.count);  // bounded by the body size (header check)
      have_vertices = true;
    }
    if (is_face) {
      for (size_t p = 0; p < el.props.size(); ++p) {
        const PlyProperty& prop = el.props[p];
        if (prop.is_list && (prop.name == "vertex_indices" || prop.name == "vertex_index")) {
          index_prop = static_cast<int>(p);
        }
      }
      out->tris.reserve(3 * el.count);  // at least one triangle per face; bounded likewise
      out->has_faces = true;
    }
    for (uint64_t row = 0; row < el.count; ++row) {
      double xyz[3] = {0, 0, 0};
      for (size_t p = 0; p < el.props.size(); ++p) {
        const PlyProperty& prop = el.props[p];
        if (!prop.is_list) {
          int axis = -1;
          for (int a = 0; a < 3; ++a) {
            if (xyz_prop[a] == static_cast<int>(p)) axis = a;
          }
          if (axis < 0) {
            SCN_RETURN_IF_ERROR(reader->Skip(prop.type));
            continue;
          }
          SCN_RETURN_IF_ERROR(reader->ReadDouble(prop.type, &xyz[axis]));
          if (!std::isfinite(xyz[axis])) {
            return reader->ErrorAt(reader->location(),
                                   absl::StrCat("non-finite coordinate in vertex ", row));
          }
          continue;
        }
        int64_t n = 0;
        SCN_RETURN_IF_ERROR(reader->ReadInt(prop.count_type, &n));
        const uint64_t count_loc = reader->location();
        if (n < 0) return reader->ErrorAt(count_loc, absl::StrCat("negative list length ", n));
        if (static_cast<uint64_t>(n) > reader->remaining() / Reader::MinBytes(prop.type) + 1) {
          return reader->ErrorAt(count_loc, absl::StrCat("list length ", n, " exceeds the ",
                                                         reader->remaining(), " bytes left"));
        }
        if (static_cast<int>(p) != index_prop) {
          SCN_RETURN_IF_ERROR(reader->Skip(prop.type, static_cast<uint64_t>(n)));
          continue;
        }
        if (n < 3) {
          return reader->ErrorAt(
              count_loc, absl::StrCat("face ", row, " has ", n, " vertices (need at least 3)"));
        }
        poly.clear();
        for (int64_t i = 0; i < n; ++i) {
          int64_t idx = 0;
          SCN_RETURN_IF_ERROR(reader->ReadInt(prop.type, &idx));
          if (idx < 0 || idx >= kMaxVertices) {
            return reader->ErrorAt(
                reader->location(),
                absl::StrCat("face ", row, " has vertex index ", idx, " out of range"));
          }
          if (idx > max_index) {
            max_index = idx;
            max_index_loc = reader->location();
          }
          poly.push_back(idx);
        }
        AppendFan(poly, &out->tris);
      }
      if (is_vertex) out->xyz.insert(out->xyz.end(), xyz, xyz + 3);
    }
  }
  if (!have_vertices) return reader->Error("PLY has no 'vertex' element");
  const int64_t nv = static_cast<int64_t>(out->xyz.size() / 3);
  if (max_index >= nv) {
    return reader->ErrorAt(max_index_loc, absl::StrCat("face vertex index ", max_index,
                                                       " out of range (", nv, " vertices)"));
  }
  return absl::OkStatus();
}

absl::Status ParsePlyData(const std::string& data, const std::string& name, bool want_faces,
                          PlyData* out) {
  if (data.empty()) return OffsetError(name, 0, "empty file");
  SCN_ASSIGN_OR_RETURN(const PlyHeader header, ParsePlyHeader(data, name));
  // Structural requirements, reported at the declaring header line.
  bool have_vertex = false;
  for (const PlyElement& el : header.elements) {
    if (el.name == "vertex") {
      have_vertex = true;
      for (const char* axis : {"x", "y", "z"}) {
        const bool found = std::any_of(el.props.begin(), el.props.end(), [&](const PlyProperty& p) {
          return p.name == axis && !p.is_list;
        });
        if (!found) {
          return LineError(name, el.line,
                           absl::StrCat("vertex element has no scalar '", axis, "' property"));
        }
      }
    }
    if (want_faces && el.name == "face") {
      const auto it = std::find_if(el.props.begin(), el.props.end(), [](const PlyProperty& p) {
        return p.is_list && (p.name == "vertex_indices" || p.name == "vertex_index");
      });
      if (it == el.props.end()) {
        return LineError(name, el.line, "face element has no 'vertex_indices' list property");
      }
      if (!IsIntegerType(it->type)) {
        return LineError(name, el.line, "face vertex indices are not an integer type");
      }
    }
  }
  if (!have_vertex) return LineError(name, header.body_line - 1, "PLY has no 'vertex' element");
  if (header.format == PlyFormat::kAscii) {
    PlyAsciiReader reader(data, header.body_offset, header.body_line, name);
    return ReadPlyBody(header, want_faces, &reader, out);
  }
  PlyBinaryReader reader(data, header.body_offset, header.format == PlyFormat::kBinaryLittleEndian,
                         name);
  return ReadPlyBody(header, want_faces, &reader, out);
}

}  // namespace

absl::StatusOr<TriangleMesh> ParsePly(const std::string& data, const std::string& name) {
  PlyData ply;
  SCN_RETURN_IF_ERROR(ParsePlyData(data, name, /*want_faces=*/true, &ply));
  if (ply.xyz.empty())
    return absl::InvalidArgumentError(absl::StrCat(name, ": PLY has no vertices"));
  if (ply.tris.empty()) return absl::InvalidArgumentError(absl::StrCat(name, ": PLY has no faces"));
  return MakeMesh(ply.xyz, ply.tris);
}

absl::StatusOr<TriangleMesh> LoadPly(const std::string& path) {
  SCN_ASSIGN_OR_RETURN(const std::string data, ReadFile(path));
  return ParsePly(data, path);
}

absl::Status SavePly(const std::string& path, const TriangleMesh& mesh) {
  SCN_RETURN_IF_ERROR(ValidateForWrite(path, mesh));
  std::string out = absl::StrCat(
      "ply\nformat binary_little_endian 1.0\ncomment written by scenecollisionnet\n"
      "element vertex ",
      mesh.num_vertices(),
      "\nproperty double x\nproperty double y\nproperty double z\n"
      "element face ",
      mesh.num_faces(), "\nproperty list uchar int vertex_indices\nend_header\n");
  out.reserve(out.size() + 24 * mesh.num_vertices() + 13 * mesh.num_faces());
  for (int64_t i = 0; i < mesh.num_vertices(); ++i) {
    for (int c = 0; c < 3; ++c) AppendLittleEndian<double>(&out, mesh.vertices(i, c));
  }
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    AppendLittleEndian<uint8_t>(&out, 3);
    for (int c = 0; c < 3; ++c) AppendLittleEndian<int32_t>(&out, mesh.faces(f, c));
  }
  return WriteFile(path, out);
}

absl::Status SavePointCloudPly(const std::string& path, const PointCloud& cloud) {
  if (!cloud.allFinite()) {
    return absl::InvalidArgumentError(absl::StrCat(path, ": cloud has NaN or infinite points"));
  }
  std::string out = absl::StrCat(
      "ply\nformat binary_little_endian 1.0\ncomment written by scenecollisionnet\n"
      "element vertex ",
      cloud.rows(), "\nproperty float x\nproperty float y\nproperty float z\nend_header\n");
  out.reserve(out.size() + 12 * cloud.rows());
  for (int64_t i = 0; i < cloud.rows(); ++i) {
    for (int c = 0; c < 3; ++c) AppendLittleEndian<float>(&out, cloud(i, c));
  }
  return WriteFile(path, out);
}

absl::StatusOr<PointCloud> LoadPointCloudPly(const std::string& path) {
  SCN_ASSIGN_OR_RETURN(const std::string data, ReadFile(path));
  PlyData ply;
  SCN_RETURN_IF_ERROR(ParsePlyData(data, path, /*want_faces=*/false, &ply));
  const int64_t n = static_cast<int64_t>(ply.xyz.size() / 3);
  PointCloud cloud(n, 3);
  for (int64_t i = 0; i < n; ++i) {
    for (int c = 0; c < 3; ++c) {
      cloud(i, c) = static_cast<float>(ply.xyz[3 * i + c]);
      if (!std::isfinite(cloud(i, c))) {
        return absl::InvalidArgumentError(
            absl::StrCat(path, ": point ", i, " exceeds the float32 range"));
      }
    }
  }
  return cloud;
}

}  // namespace scn
