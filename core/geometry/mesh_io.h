// Mesh loaders and writers. Every loader rejects malformed input with an
// InvalidArgument status naming the file, the line (text formats) or byte
// offset (binary formats) and the reason (NotFound for a missing file); none
// crashes on any input.
// Units are whatever the file holds; the project treats them as metres.
#pragma once

#include <string>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn {

// Dispatches on the extension (.obj, .stl, .ply; case-insensitive).
absl::StatusOr<TriangleMesh> LoadMesh(const std::string& path);

// OBJ: `v` and `f` records; polygons are fan-triangulated; negative
// (relative) indices and v/vt/vn forms are accepted; other records ignored.
absl::StatusOr<TriangleMesh> LoadObj(const std::string& path);
// STL: binary or ASCII (detected by content, not the "solid" prefix alone).
// Duplicate vertices are welded exactly.
absl::StatusOr<TriangleMesh> LoadStl(const std::string& path);
// PLY: ascii, binary_little_endian and binary_big_endian; vertex x y z
// (float or double) and face vertex_indices lists.
absl::StatusOr<TriangleMesh> LoadPly(const std::string& path);
// Parses from memory; `name` is used in error messages.
absl::StatusOr<TriangleMesh> ParseObj(const std::string& data, const std::string& name);
absl::StatusOr<TriangleMesh> ParseStl(const std::string& data, const std::string& name);
absl::StatusOr<TriangleMesh> ParsePly(const std::string& data, const std::string& name);

absl::Status SaveObj(const std::string& path, const TriangleMesh& mesh);
absl::Status SaveBinaryStl(const std::string& path, const TriangleMesh& mesh);
absl::Status SavePly(const std::string& path, const TriangleMesh& mesh);  // binary LE

// Point clouds as PLY (vertex x y z float), for users and viewers.
absl::Status SavePointCloudPly(const std::string& path, const PointCloud& cloud);
absl::StatusOr<PointCloud> LoadPointCloudPly(const std::string& path);

}  // namespace scn
