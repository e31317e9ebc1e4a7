#include "client/cloud_io.h"

#include <cmath>
#include <cstring>
#include <sstream>

#include "absl/strings/ascii.h"
#include "absl/strings/match.h"
#include "absl/strings/numbers.h"
#include "absl/strings/str_cat.h"
#include "absl/strings/str_split.h"
#include "core/common/file_io.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/pose_rows.h"
#include "nlohmann/json.hpp"

namespace scn::client {
namespace {

struct PcdField {
  std::string name;
  int size = 4;
  char type = 'F';
  int count = 1;
  int offset = 0;  // bytes into a binary record
};

bool EndsWithNoCase(const std::string& s, const std::string& suffix) {
  return absl::EndsWithIgnoreCase(s, suffix);
}

}  // namespace

absl::StatusOr<PointCloud> LoadPointCloudPcd(const std::string& path, int64_t* dropped) {
  auto data = ReadFile(path);
  if (!data.ok()) return data.status();
  const std::string& d = *data;
  auto err = [&](int line, const std::string& what) {
    return absl::InvalidArgumentError(absl::StrCat(path, ":", line, ": ", what));
  };

  std::vector<PcdField> fields;
  int64_t points = -1, width = -1, height = 1;
  std::string mode;
  size_t pos = 0;
  int line_no = 0;
  while (pos < d.size() && mode.empty()) {
    size_t eol = d.find('\n', pos);
    if (eol == std::string::npos) eol = d.size();
    std::string line(absl::StripAsciiWhitespace(d.substr(pos, eol - pos)));
    pos = eol + 1;
    ++line_no;
    if (line.empty() || line[0] == '#') continue;
    std::vector<std::string> tok = absl::StrSplit(line, ' ', absl::SkipWhitespace());
    const std::string key = absl::AsciiStrToUpper(tok[0]);
    auto ints = [&](std::vector<int>* out) -> bool {
      out->clear();
      for (size_t i = 1; i < tok.size(); ++i) {
        int v;
        if (!absl::SimpleAtoi(tok[i], &v)) return false;
        out->push_back(v);
      }
      return true;
    };
    std::vector<int> vals;
    if (key == "VERSION" || key == "VIEWPOINT") continue;
    if (key == "FIELDS") {
      fields.clear();
      for (size_t i = 1; i < tok.size(); ++i) fields.push_back(PcdField{tok[i]});
    } else if (key == "SIZE" || key == "COUNT") {
      if (!ints(&vals) || vals.size() != fields.size())
        return err(line_no, absl::StrCat(key, " needs one integer per field"));
      for (size_t i = 0; i < fields.size(); ++i)
        (key == "SIZE" ? fields[i].size : fields[i].count) = vals[i];
    } else if (key == "TYPE") {
      if (tok.size() - 1 != fields.size()) return err(line_no, "TYPE needs one letter per field");
      for (size_t i = 0; i < fields.size(); ++i) fields[i].type = tok[i + 1][0];
    } else if (key == "WIDTH" || key == "HEIGHT" || key == "POINTS") {
      int64_t v;
      if (tok.size() != 2 || !absl::SimpleAtoi(tok[1], &v) || v < 0)
        return err(line_no, absl::StrCat(key, " needs one non-negative integer"));
      (key == "WIDTH" ? width : key == "HEIGHT" ? height : points) = v;
    } else if (key == "DATA") {
      if (tok.size() != 2) return err(line_no, "DATA needs ascii or binary");
      mode = absl::AsciiStrToLower(tok[1]);
    } else {
      return err(line_no, absl::StrCat("unknown header line '", tok[0], "'"));
    }
  }
  if (mode.empty()) return err(line_no, "no DATA line: not a PCD file?");
  if (mode == "binary_compressed")
    return err(line_no,
               "DATA binary_compressed is not supported; convert to binary or ascii first "
               "(e.g. pcl_convert_pcd_ascii_binary in 1)");
  if (mode != "ascii" && mode != "binary")
    return err(line_no, absl::StrCat("DATA '", mode, "' is not ascii or binary"));
  if (points < 0) points = width >= 0 ? width * height : -1;
  if (points < 0) return err(line_no, "neither POINTS nor WIDTH given");

  int xyz[3] = {-1, -1, -1};
  int record = 0, value_index = 0;
  std::vector<int> value_of(fields.size());
  for (size_t i = 0; i < fields.size(); ++i) {
    fields[i].offset = record;
    value_of[i] = value_index;
    record += fields[i].size * fields[i].count;
    value_index += fields[i].count;
    for (int a = 0; a < 3; ++a)
      if (fields[i].name == std::string(1, "xyz"[a])) xyz[a] = static_cast<int>(i);
  }
  for (int a = 0; a < 3; ++a) {
    if (xyz[a] < 0) return err(line_no, "FIELDS lacks x, y or z");
    const PcdField& f = fields[xyz[a]];
    if (f.type != 'F' || (f.size != 4 && f.size != 8) || f.count != 1)
      return err(line_no, absl::StrCat("field ", f.name, " must be TYPE F, SIZE 4 or 8, COUNT 1"));
  }

  PointCloud cloud(points, 3);
  int64_t kept = 0, bad = 0;
  if (mode == "binary") {
    if (d.size() - std::min(pos, d.size()) < static_cast<size_t>(points) * record)
      return err(line_no, absl::StrCat("binary data holds fewer than ", points, " records of ",
                                       record, " bytes"));
    const char* base = d.data() + pos;
    for (int64_t i = 0; i < points; ++i) {
      float p[3];
      for (int a = 0; a < 3; ++a) {
        const PcdField& f = fields[xyz[a]];
        const char* src = base + i * record + f.offset;
        if (f.size == 4) {
          std::memcpy(&p[a], src, 4);
        } else {
          double v;
          std::memcpy(&v, src, 8);
          p[a] = static_cast<float>(v);
        }
      }
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        ++bad;
        continue;
      }
      cloud.row(kept++) << p[0], p[1], p[2];
    }
  } else {
    std::istringstream in(d.substr(std::min(pos, d.size())));
    std::string line;
    int64_t i = 0;
    while (i < points && std::getline(in, line)) {
      ++line_no;
      std::vector<std::string> tok =
          absl::StrSplit(line, absl::ByAnyChar(" \t\r"), absl::SkipEmpty());
      if (tok.empty()) continue;
      if (static_cast<int>(tok.size()) < value_index)
        return err(line_no, absl::StrCat("expected ", value_index, " values, found ", tok.size()));
      float p[3];
      for (int a = 0; a < 3; ++a) {
        const std::string& t = tok[value_of[xyz[a]]];
        double v;
        if (absl::AsciiStrToLower(t) == "nan") {
          v = std::nan("");
        } else if (!absl::SimpleAtod(t, &v)) {
          return err(line_no, absl::StrCat("'", t, "' is not a number"));
        }
        p[a] = static_cast<float>(v);
      }
      ++i;
      if (!std::isfinite(p[0]) || !std::isfinite(p[1]) || !std::isfinite(p[2])) {
        ++bad;
        continue;
      }
      cloud.row(kept++) << p[0], p[1], p[2];
    }
    if (i < points)
      return err(line_no, absl::StrCat("file ends after ", i, " of ", points, " points"));
  }
  cloud.conservativeResize(kept, 3);
  if (dropped) *dropped = bad;
  return cloud;
}

absl::StatusOr<PointCloud> LoadCloudFile(const std::string& path) {
  if (EndsWithNoCase(path, ".ply")) return LoadPointCloudPly(path);
  if (EndsWithNoCase(path, ".pcd")) return LoadPointCloudPcd(path);
  return absl::InvalidArgumentError(
      absl::StrCat(path, ": unknown cloud format (use .ply or .pcd)"));
}

absl::StatusOr<std::vector<std::vector<double>>> ParseRows(const std::string& text, bool json,
                                                           const std::string& json_key) {
  std::vector<std::vector<double>> rows;
  if (json) {
    nlohmann::json j;
    try {
      j = nlohmann::json::parse(text);
    } catch (const std::exception& e) {
      return absl::InvalidArgumentError(absl::StrCat("bad JSON: ", e.what()));
    }
    if (j.is_object()) {
      if (!j.contains(json_key))
        return absl::InvalidArgumentError(absl::StrCat("JSON object has no \"", json_key, "\""));
      j = j[json_key];
    }
    if (!j.is_array()) return absl::InvalidArgumentError("JSON must be an array of rows");
    for (size_t r = 0; r < j.size(); ++r) {
      if (!j[r].is_array())
        return absl::InvalidArgumentError(absl::StrCat("JSON row ", r, " is not an array"));
      std::vector<double> row;
      for (const auto& v : j[r]) {
        if (!v.is_number())
          return absl::InvalidArgumentError(absl::StrCat("JSON row ", r, " has a non-number"));
        row.push_back(v.get<double>());
      }
      rows.push_back(std::move(row));
    }
    return rows;
  }
  std::istringstream in(text);
  std::string line;
  int line_no = 0;
  while (std::getline(in, line)) {
    ++line_no;
    const size_t hash = line.find('#');
    if (hash != std::string::npos) line = line.substr(0, hash);
    std::vector<std::string> tok =
        absl::StrSplit(line, absl::ByAnyChar(", \t;\r"), absl::SkipEmpty());
    if (tok.empty()) continue;
    std::vector<double> row;
    bool numeric = true;
    for (const auto& t : tok) {
      double v;
      if (!absl::SimpleAtod(t, &v)) {
        numeric = false;
        break;
      }
      row.push_back(v);
    }
    if (!numeric) {
      if (rows.empty()) continue;  // a header line
      return absl::InvalidArgumentError(absl::StrCat("line ", line_no, " is not all numbers"));
    }
    rows.push_back(std::move(row));
  }
  return rows;
}

absl::StatusOr<std::vector<float>> PosesFromRows(const std::vector<std::vector<double>>& rows) {
  std::vector<float> out;
  out.reserve(rows.size() * 12);
  for (size_t r = 0; r < rows.size(); ++r) {
    const auto& v = rows[r];
    float p[12];
    if (v.size() == 12) {
      for (int k = 0; k < 12; ++k) p[k] = static_cast<float>(v[k]);
    } else if (v.size() == 16) {
      for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) p[3 * i + j] = static_cast<float>(v[4 * i + j]);
      for (int i = 0; i < 3; ++i) p[9 + i] = static_cast<float>(v[4 * i + 3]);
    } else if (v.size() == 7) {
      Eigen::Quaterniond q(v[3], v[4], v[5], v[6]);
      if (!(q.norm() > 1e-9))
        return absl::InvalidArgumentError(absl::StrCat("pose ", r, ": zero quaternion"));
      q.normalize();
      Pose X = Pose::Identity();
      X.linear() = q.toRotationMatrix();
      X.translation() = Vec3(v[0], v[1], v[2]);
      PoseToRow12(X, p);
    } else {
      return absl::InvalidArgumentError(absl::StrCat(
          "pose ", r, " has ", v.size(),
          " numbers; use 12 (R row-major, t), 16 (4x4 row-major) or 7 (x y z qw qx qy qz)"));
    }
    out.insert(out.end(), p, p + 12);
  }
  return out;
}

absl::StatusOr<std::vector<float>> LoadPosesFile(const std::string& path) {
  auto text = ReadFile(path);
  if (!text.ok()) return text.status();
  auto rows = ParseRows(*text, EndsWithNoCase(path, ".json"), "poses");
  if (!rows.ok())
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", rows.status().message()));
  auto poses = PosesFromRows(*rows);
  if (!poses.ok())
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", poses.status().message()));
  return poses;
}

absl::StatusOr<std::vector<double>> LoadConfigsFile(const std::string& path,
                                                    std::vector<double>* openings) {
  auto text = ReadFile(path);
  if (!text.ok()) return text.status();
  auto rows = ParseRows(*text, EndsWithNoCase(path, ".json"), "configs");
  if (!rows.ok())
    return absl::InvalidArgumentError(absl::StrCat(path, ": ", rows.status().message()));
  std::vector<double> joints;
  openings->clear();
  int with = 0, without = 0;
  for (size_t r = 0; r < rows->size(); ++r) {
    const auto& v = (*rows)[r];
    if (v.size() != 7 && v.size() != 8)
      return absl::InvalidArgumentError(absl::StrCat(path, ": configuration ", r, " has ", v.size(),
                                                     " numbers; use 7 joints (+ opening)"));
    joints.insert(joints.end(), v.begin(), v.begin() + 7);
    if (v.size() == 8) {
      openings->push_back(v[7]);
      ++with;
    } else {
      ++without;
    }
  }
  if (with > 0 && without > 0)
    return absl::InvalidArgumentError(
        absl::StrCat(path, ": some configurations give an opening and some do not"));
  return joints;
}

}  // namespace scn::client
