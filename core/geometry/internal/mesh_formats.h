// What the mesh formats (obj_io.cc, stl_io.cc, ply_io.cc) share: error
// messages, locale-independent number and token parsing, and mesh assembly.
// Internal: only core/geometry .cc files include it; mesh_io.h is the API.
//
// Every parser works on an in-memory copy of the file and checks each count
// against the bytes that remain before it sizes anything, so no input can
// make it read out of bounds or allocate more than a small multiple of the
// file size.
#pragma once

#include <algorithm>
#include <cstdint>
#include <limits>
#include <string>
#include <vector>

#include "absl/status/status.h"
#include "absl/strings/string_view.h"
#include "core/geometry/types.h"

namespace scn::internal {

// Faces store int32 indices.
constexpr int64_t kMaxVertices = std::numeric_limits<int32_t>::max();

// ---------------------------------------------------------------------------
// Errors (InvalidArgument, prefixed with the file's name).

// A token quoted in an error message: escaped and shortened.
std::string Quote(absl::string_view token);
absl::Status LineError(const std::string& name, int64_t line, absl::string_view reason);
absl::Status OffsetError(const std::string& name, uint64_t offset, absl::string_view reason);

// ---------------------------------------------------------------------------
// Numbers and tokens.

inline bool IsSpace(char c) {
  return c == ' ' || c == '\t' || c == '\r' || c == '\n' || c == '\v' || c == '\f';
}

// Locale-independent; the whole token must be a number. A leading '+' is
// accepted (std::from_chars does not).
bool ParseDouble(absl::string_view tok, double* out);
bool ParseInt64(absl::string_view tok, int64_t* out);
bool ParseUint64(absl::string_view tok, uint64_t* out);

// Pops the next whitespace-separated token of one line; empty at the end.
inline absl::string_view NextToken(absl::string_view* rest) {
  size_t i = 0;
  while (i < rest->size() && IsSpace((*rest)[i])) ++i;
  size_t j = i;
  while (j < rest->size() && !IsSpace((*rest)[j])) ++j;
  const absl::string_view tok = rest->substr(i, j - i);
  rest->remove_prefix(j);
  return tok;
}

// Whitespace-separated tokens across lines, with 1-based line numbers.
class Tokenizer {
 public:
  explicit Tokenizer(absl::string_view data, size_t pos = 0, int64_t line = 1)
      : data_(data), pos_(pos), line_(line), token_line_(line) {}

  // False at the end of the data.
  bool Next(absl::string_view* tok) {
    while (pos_ < data_.size() && IsSpace(data_[pos_])) {
      if (data_[pos_] == '\n') ++line_;
      ++pos_;
    }
    token_line_ = line_;
    if (pos_ >= data_.size()) return false;
    const size_t start = pos_;
    while (pos_ < data_.size() && !IsSpace(data_[pos_])) ++pos_;
    *tok = data_.substr(start, pos_ - start);
    return true;
  }

  void SkipRestOfLine() {
    while (pos_ < data_.size() && data_[pos_] != '\n') ++pos_;
  }

  // Line of the last token returned (or of the end of data after a miss).
  int64_t line() const { return token_line_; }
  size_t remaining() const { return data_.size() - pos_; }

 private:
  absl::string_view data_;
  size_t pos_;
  int64_t line_;
  int64_t token_line_;
};

// Iterates the lines of a text, without their '\n' and trailing '\r'.
class LineReader {
 public:
  explicit LineReader(absl::string_view data) : data_(data) {}
  bool Next(absl::string_view* line) {
    if (pos_ >= data_.size()) return false;
    size_t end = data_.find('\n', pos_);
    if (end == absl::string_view::npos) end = data_.size();
    *line = data_.substr(pos_, end - pos_);
    if (!line->empty() && line->back() == '\r') line->remove_suffix(1);
    pos_ = end + 1;
    ++line_;
    return true;
  }
  int64_t line() const { return line_; }
  // Offset of the first byte after the last line returned.
  size_t pos() const { return std::min(pos_, data_.size()); }

 private:
  absl::string_view data_;
  size_t pos_ = 0;
  int64_t line_ = 0;
};

// ---------------------------------------------------------------------------
// Mesh assembly.

// xyz: n x 3 vertex coordinates, row-major; tris: m x 3 vertex indices.
TriangleMesh MakeMesh(const std::vector<double>& xyz, const std::vector<int32_t>& tris);

// Appends the fan (p0, pi, pi+1) of a polygon given by vertex indices.
void AppendFan(const std::vector<int64_t>& poly, std::vector<int32_t>* tris);

// Checks a mesh before writing it, so we never write a file we cannot read.
absl::Status ValidateForWrite(const std::string& path, const TriangleMesh& mesh);

}  // namespace scn::internal
