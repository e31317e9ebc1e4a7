// Files the command-line client reads: point clouds (PLY, PCD) and pose or
// configuration lists (CSV, JSON).
#pragma once

#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/geometry/types.h"

namespace scn::client {

// PCD (Point Cloud Library format) versions 0.6/0.7, DATA ascii or binary,
// fields x y z of type F (size 4 or 8) among any others, COUNT 1 for x y z.
// Points with a non-finite coordinate are dropped (organised clouds mark
// holes with NaN); `dropped` receives how many. binary_compressed is not
// supported (InvalidArgument says so). Errors name the file and line.
absl::StatusOr<PointCloud> LoadPointCloudPcd(const std::string& path, int64_t* dropped = nullptr);

// .ply (scn::LoadPointCloudPly) or .pcd by extension.
absl::StatusOr<PointCloud> LoadCloudFile(const std::string& path);

// Poses as n x 12 floats [R row-major | t]. Each pose is one row of
//   12 numbers: R00 R01 R02 R10 R11 R12 R20 R21 R22 tx ty tz
//   16 numbers: a 4 x 4 homogeneous matrix, row-major (last row 0 0 0 1)
//    7 numbers: tx ty tz qw qx qy qz (unit quaternion, normalised here)
// CSV: one pose per line, comma or whitespace separated, '#' comments and a
// non-numeric header line allowed. JSON: an array of such arrays, or an
// object with such an array under "poses".
absl::StatusOr<std::vector<float>> LoadPosesFile(const std::string& path);
absl::StatusOr<std::vector<float>> PosesFromRows(const std::vector<std::vector<double>>& rows);

// Robot configurations: rows of 7 joint angles (radians), optionally an 8th
// value, the finger opening (m). CSV or JSON as above ("configs" key).
// `openings` is filled when every row has 8 values, and left empty when none
// has; mixed rows are an error.
absl::StatusOr<std::vector<double>> LoadConfigsFile(const std::string& path,
                                                    std::vector<double>* openings);

// Rows of numbers from CSV or JSON text (`json_key` for the object form).
absl::StatusOr<std::vector<std::vector<double>>> ParseRows(const std::string& text, bool json,
                                                           const std::string& json_key);

}  // namespace scn::client
