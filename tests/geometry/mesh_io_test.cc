#include "core/geometry/mesh_io.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>
#include <string>
#include <vector>

#include "core/common/random.h"
#include "core/geometry/mesh_properties.h"

namespace scn {
namespace {

using ::absl::StatusCode;

std::string TempPath(const std::string& name) {
  return ::testing::TempDir() + "scn_mesh_io_test_" + name;
}

void WriteString(const std::string& path, const std::string& data) {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  ASSERT_TRUE(out.good()) << path;
  out.write(data.data(), static_cast<std::streamsize>(data.size()));
  ASSERT_TRUE(out.good()) << path;
}

std::string ReadString(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

bool Contains(absl::string_view haystack, absl::string_view needle) {
  return haystack.find(needle) != absl::string_view::npos;
}

// Little- and big-endian byte writers for hand-made binary files.
template <typename T>
void PutLE(std::string* out, T v) {
  unsigned char b[sizeof(T)];
  std::memcpy(b, &v, sizeof(T));
  const uint16_t probe = 1;
  const bool host_le = *reinterpret_cast<const unsigned char*>(&probe) == 1;
  if (!host_le) std::reverse(b, b + sizeof(T));
  out->append(reinterpret_cast<const char*>(b), sizeof(T));
}
template <typename T>
void PutBE(std::string* out, T v) {
  std::string le;
  PutLE(&le, v);
  out->append(le.rbegin(), le.rend());
}

// An axis-aligned box with outward, counter-clockwise faces.
TriangleMesh MakeBox(const Vec3& lo, const Vec3& hi) {
  TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int v = 0; v < 8; ++v) {
    m.vertices.row(v) << (v & 1 ? hi.x() : lo.x()), (v & 2 ? hi.y() : lo.y()),
        (v & 4 ? hi.z() : lo.z());
  }
  // Outward quads of vertex ids (bit 0 = x, bit 1 = y, bit 2 = z).
  const int quads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                           {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};
  m.faces.resize(12, 3);
  for (int q = 0; q < 6; ++q) {
    m.faces.row(2 * q) << quads[q][0], quads[q][1], quads[q][2];
    m.faces.row(2 * q + 1) << quads[q][0], quads[q][2], quads[q][3];
  }
  return m;
}

TriangleMesh UnitCube() { return MakeBox(Vec3::Zero(), Vec3::Ones()); }

// Every face index in range and every vertex finite.
void ExpectValidMesh(const TriangleMesh& m) {
  ASSERT_GT(m.num_faces(), 0);
  EXPECT_TRUE(m.vertices.allFinite());
  EXPECT_GE(m.faces.minCoeff(), 0);
  EXPECT_LT(m.faces.maxCoeff(), m.num_vertices());
}

// A unit cube written with several OBJ face forms, polygons, negative
// indices, comments, CRLF line ends and ignored records.
std::string CubeObj() {
  return "# a unit cube\n"
         "mtllib cube.mtl\n"
         "o cube\r\n"
         "v 0 0 0\n"
         "v 1 0 0\n"
         "v 0 1 0\n"
         "v 1 1 0  # trailing comment\n"
         "v 0 0 1\n"
         "v 1.0 0 1e0\n"
         "v 0 +1 1 1.0\n"         // optional w
         "v 1 1 1 0.5 0.5 0.5\n"  // vertex colour
         "vt 0 0\n"
         "vn 0 0 1\n"
         "g faces\n"
         "usemtl grey\n"
         "s off\n"
         "f 1 5 7 3\n"
         "f 2/1 4/1 8/1 6/1\r\n"
         "f 1//1 2//1 6//1 5//1\n"
         "f 3/1/1 7/1/1 8/1/1 4/1/1\n"
         "f -8 -6 -5 -7\n"
         "f 5 6 8\n"
         "\n"
         "f 5 8 7\n";
}

std::string AsciiStl(const TriangleMesh& m) {
  std::ostringstream out;
  out.precision(17);
  out << "solid test object\n";
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    out << "  facet normal 0 0 0\n    outer loop\n";
    for (int k = 0; k < 3; ++k) {
      const auto v = m.vertices.row(m.faces(f, k));
      out << "      vertex " << v(0) << " " << v(1) << " " << v(2) << "\n";
    }
    out << "    endloop\n  endfacet\n";
  }
  out << "endsolid test object\n";
  return out.str();
}

// Binary STL whose header starts with "solid", as many exporters write.
std::string BinaryStl(const TriangleMesh& m) {
  std::string out = "solid but binary";
  out.resize(80, ' ');
  PutLE<uint32_t>(&out, static_cast<uint32_t>(m.num_faces()));
  for (int64_t f = 0; f < m.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) PutLE<float>(&out, 0.0f);
    for (int k = 0; k < 3; ++k) {
      for (int c = 0; c < 3; ++c)
        PutLE<float>(&out, static_cast<float>(m.vertices(m.faces(f, k), c)));
    }
    PutLE<uint16_t>(&out, 0);
  }
  return out;
}

// The cube's faces as the six outward quads (vertex ids as in MakeBox).
const int kCubeQuads[6][4] = {{0, 4, 6, 2}, {1, 3, 7, 5}, {0, 1, 5, 4},
                              {2, 6, 7, 3}, {0, 2, 3, 1}, {4, 5, 7, 6}};

std::string AsciiPlyCube() {
  std::string out =
      "ply\n"
      "format ascii 1.0\n"
      "comment a unit cube\n"
      "element vertex 8\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "property uchar red\n"
      "element face 6\n"
      "property list uchar int vertex_indices\n"
      "end_header\n";
  for (int v = 0; v < 8; ++v) {
    out += std::to_string(v & 1) + " " + std::to_string((v >> 1) & 1) + " " +
           std::to_string((v >> 2) & 1) + " 200\n";
  }
  for (const auto& q : kCubeQuads) {
    out += "4 " + std::to_string(q[0]) + " " + std::to_string(q[1]) + " " + std::to_string(q[2]) +
           " " + std::to_string(q[3]) + "\n";
  }
  return out;
}

// Binary little endian: double coordinates after a skipped float, `int`
// counts with `uint` indices named vertex_index, a skipped face property and
// a skipped trailing element with a list.
std::string BinaryLePlyCube() {
  std::string out =
      "ply\n"
      "format binary_little_endian 1.0\n"
      "element vertex 8\n"
      "property float confidence\n"
      "property double x\n"
      "property double y\n"
      "property double z\n"
      "property short label\n"
      "element face 6\n"
      "property list int uint vertex_index\n"
      "property uchar flags\n"
      "element material 2\n"
      "property list uchar float rgb\n"
      "end_header\n";
  for (int v = 0; v < 8; ++v) {
    PutLE<float>(&out, 0.5f);
    PutLE<double>(&out, v & 1);
    PutLE<double>(&out, (v >> 1) & 1);
    PutLE<double>(&out, (v >> 2) & 1);
    PutLE<int16_t>(&out, -3);
  }
  for (const auto& q : kCubeQuads) {
    PutLE<int32_t>(&out, 4);
    for (int k = 0; k < 4; ++k) PutLE<uint32_t>(&out, static_cast<uint32_t>(q[k]));
    PutLE<uint8_t>(&out, 7);
  }
  for (int m = 0; m < 2; ++m) {
    PutLE<uint8_t>(&out, 3);
    for (int k = 0; k < 3; ++k) PutLE<float>(&out, 0.25f);
  }
  return out;
}

std::string BinaryBePlyCube() {
  std::string out =
      "ply\n"
      "format binary_big_endian 1.0\n"
      "element vertex 8\n"
      "property float x\n"
      "property float y\n"
      "property float z\n"
      "element face 6\n"
      "property list uchar int vertex_indices\n"
      "end_header\n";
  for (int v = 0; v < 8; ++v) {
    PutBE<float>(&out, static_cast<float>(v & 1));
    PutBE<float>(&out, static_cast<float>((v >> 1) & 1));
    PutBE<float>(&out, static_cast<float>((v >> 2) & 1));
  }
  for (const auto& q : kCubeQuads) {
    PutBE<uint8_t>(&out, 4);
    for (int k = 0; k < 4; ++k) PutBE<int32_t>(&out, q[k]);
  }
  return out;
}

void ExpectUnitCube(const absl::StatusOr<TriangleMesh>& mesh) {
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  ExpectValidMesh(*mesh);
  EXPECT_EQ(mesh->num_vertices(), 8);
  EXPECT_EQ(mesh->num_faces(), 12);
  EXPECT_NEAR(ComputeVolume(*mesh), 1.0, 1e-12);
  EXPECT_NEAR(ComputeSurfaceArea(*mesh), 6.0, 1e-12);
  const Aabb box = ComputeBounds(*mesh);
  EXPECT_LT((box.min - Vec3::Zero()).norm(), 1e-12);
  EXPECT_LT((box.max - Vec3::Ones()).norm(), 1e-12);
}

// Checks the status code and that the message names the file and `where`.
void ExpectError(const absl::Status& s, StatusCode code, const std::string& name,
                 const std::string& where) {
  EXPECT_EQ(s.code(), code) << s;
  EXPECT_TRUE(Contains(s.message(), name)) << s;
  EXPECT_TRUE(Contains(s.message(), where)) << "expected '" << where << "' in: " << s;
}

// ---------------------------------------------------------------------------
// Good files.

TEST(MeshIoTest, ObjCube) {
  const std::string path = TempPath("cube.obj");
  WriteString(path, CubeObj());
  const absl::StatusOr<TriangleMesh> mesh = LoadObj(path);
  ExpectUnitCube(mesh);
  // The first quad is fanned from its first vertex.
  EXPECT_EQ(mesh->faces.row(0), (Eigen::RowVector3i(0, 4, 6)));
  EXPECT_EQ(mesh->faces.row(1), (Eigen::RowVector3i(0, 6, 2)));
  // The negative-index quad resolves to vertices 1 3 4 2 (1-based).
  EXPECT_EQ(mesh->faces.row(8), (Eigen::RowVector3i(0, 2, 3)));
  ExpectUnitCube(LoadMesh(path));
}

TEST(MeshIoTest, ObjForwardReferenceIsResolvedAtTheEnd) {
  const absl::StatusOr<TriangleMesh> mesh =
      ParseObj("f 1 2 3\nv 0 0 0\nv 1 0 0\nv 0 1 0\n", "fwd.obj");
  ASSERT_TRUE(mesh.ok()) << mesh.status();
  EXPECT_EQ(mesh->num_faces(), 1);
}

TEST(MeshIoTest, AsciiStlCube) {
  const std::string path = TempPath("cube_ascii.stl");
  WriteString(path, AsciiStl(UnitCube()));
  ExpectUnitCube(LoadStl(path));  // welded back to 8 vertices
  ExpectUnitCube(LoadMesh(path));
}

TEST(MeshIoTest, AsciiStlCaseInsensitiveAndSeveralSolids) {
  std::string text = AsciiStl(UnitCube());
  const size_t half = text.find("  facet", text.size() / 2);
  text.insert(half, "endsolid a\nSOLID b\n");
  const absl::StatusOr<TriangleMesh> mesh = ParseStl(text, "two.stl");
  ExpectUnitCube(mesh);
}

TEST(MeshIoTest, BinaryStlCube) {
  const std::string path = TempPath("cube_binary.stl");
  const std::string bytes = BinaryStl(UnitCube());
  ASSERT_EQ(bytes.size(), 84u + 50u * 12u);
  WriteString(path, bytes);
  ExpectUnitCube(LoadStl(path));
}

TEST(MeshIoTest, AsciiPlyCube) {
  const std::string path = TempPath("cube_ascii.ply");
  WriteString(path, AsciiPlyCube());
  ExpectUnitCube(LoadPly(path));
}

TEST(MeshIoTest, BinaryLittleEndianPlyCube) {
  const std::string path = TempPath("cube_le.ply");
  WriteString(path, BinaryLePlyCube());
  ExpectUnitCube(LoadPly(path));
}

TEST(MeshIoTest, BinaryBigEndianPlyCube) {
  const std::string path = TempPath("cube_be.PLY");
  WriteString(path, BinaryBePlyCube());
  ExpectUnitCube(LoadPly(path));
  ExpectUnitCube(LoadMesh(path));  // extension matched case-insensitively
}

// ---------------------------------------------------------------------------
// Writers.

TriangleMesh OddBox() { return MakeBox(Vec3(0.1, -0.35, 2.0 / 3.0), Vec3(1.7, 0.2, 3.25)); }

TEST(MeshIoTest, ObjRoundTripIsExact) {
  const TriangleMesh box = OddBox();
  const std::string path = TempPath("roundtrip.obj");
  ASSERT_TRUE(SaveObj(path, box).ok());
  const absl::StatusOr<TriangleMesh> back = LoadObj(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->vertices, box.vertices);
  EXPECT_EQ(back->faces, box.faces);
}

TEST(MeshIoTest, PlyRoundTripIsExact) {
  const TriangleMesh box = OddBox();
  const std::string path = TempPath("roundtrip.ply");
  ASSERT_TRUE(SavePly(path, box).ok());
  EXPECT_EQ(ReadString(path).rfind("ply\nformat binary_little_endian 1.0\n", 0), 0u);
  const absl::StatusOr<TriangleMesh> back = LoadMesh(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(back->vertices, box.vertices);
  EXPECT_EQ(back->faces, box.faces);
}

TEST(MeshIoTest, BinaryStlRoundTripToFloatPrecision) {
  const TriangleMesh box = OddBox();
  const std::string path = TempPath("roundtrip.stl");
  ASSERT_TRUE(SaveBinaryStl(path, box).ok());
  const std::string bytes = ReadString(path);
  ASSERT_EQ(bytes.size(), 84u + 50u * 12u);
  EXPECT_NE(bytes.rfind("solid", 0), 0u);  // binary header must not look ASCII
  const absl::StatusOr<TriangleMesh> back = LoadStl(path);
  ASSERT_TRUE(back.ok()) << back.status();
  ASSERT_EQ(back->num_vertices(), 8);
  ASSERT_EQ(back->num_faces(), 12);
  EXPECT_NEAR(ComputeVolume(*back), ComputeVolume(box), 1e-6);
  for (int64_t f = 0; f < 12; ++f) {
    for (int k = 0; k < 3; ++k) {
      const Vec3 a = back->vertices.row(back->faces(f, k)).transpose();
      const Vec3 b = box.vertices.row(box.faces(f, k)).transpose();
      EXPECT_LT((a - b).norm(), 1e-6);
    }
  }
}

TEST(MeshIoTest, PointCloudRoundTrip) {
  PointCloud cloud(100, 3);
  Rng rng(11);
  for (int i = 0; i < cloud.rows(); ++i) {
    for (int c = 0; c < 3; ++c) cloud(i, c) = static_cast<float>(rng.Uniform(-2, 2));
  }
  const std::string path = TempPath("cloud.ply");
  ASSERT_TRUE(SavePointCloudPly(path, cloud).ok());
  const absl::StatusOr<PointCloud> back = LoadPointCloudPly(path);
  ASSERT_TRUE(back.ok()) << back.status();
  EXPECT_EQ(*back, cloud);

  const std::string empty_path = TempPath("cloud_empty.ply");
  ASSERT_TRUE(SavePointCloudPly(empty_path, PointCloud(0, 3)).ok());
  const absl::StatusOr<PointCloud> empty = LoadPointCloudPly(empty_path);
  ASSERT_TRUE(empty.ok()) << empty.status();
  EXPECT_EQ(empty->rows(), 0);
}

TEST(MeshIoTest, PointCloudFromAsciiDoublePlyIgnoresFaces) {
  const std::string path = TempPath("cloud_ascii.ply");
  WriteString(path,
              "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
              "property double z\nproperty double intensity\nelement face 1\n"
              "property list uchar int vertex_indices\nend_header\n"
              "0.5 1.5 -2.5 9\n1 2 3 9\n-1e-3 0 4 9\n3 0 1 2\n");
  const absl::StatusOr<PointCloud> cloud = LoadPointCloudPly(path);
  ASSERT_TRUE(cloud.ok()) << cloud.status();
  ASSERT_EQ(cloud->rows(), 3);
  EXPECT_FLOAT_EQ((*cloud)(0, 2), -2.5f);
  EXPECT_FLOAT_EQ((*cloud)(2, 0), -1e-3f);
  // The cube PLY files load as clouds of their vertices.
  const std::string cube = TempPath("cube_cloud.ply");
  WriteString(cube, BinaryBePlyCube());
  const absl::StatusOr<PointCloud> corners = LoadPointCloudPly(cube);
  ASSERT_TRUE(corners.ok()) << corners.status();
  EXPECT_EQ(corners->rows(), 8);
}

TEST(MeshIoTest, WritersRejectBadInput) {
  TriangleMesh bad = UnitCube();
  bad.faces(3, 1) = 8;
  const std::string path = TempPath("bad_write.obj");
  EXPECT_EQ(SaveObj(path, bad).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(SavePly(path, bad).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(SaveBinaryStl(path, bad).code(), StatusCode::kInvalidArgument);
  EXPECT_EQ(SaveObj(path, TriangleMesh()).code(), StatusCode::kInvalidArgument);
  TriangleMesh nan = UnitCube();
  nan.vertices(0, 0) = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(SavePly(path, nan).code(), StatusCode::kInvalidArgument);
  PointCloud cloud = PointCloud::Zero(2, 3);
  cloud(1, 1) = std::numeric_limits<float>::infinity();
  EXPECT_EQ(SavePointCloudPly(path, cloud).code(), StatusCode::kInvalidArgument);
  const std::string nowhere = TempPath("no_such_dir/x.obj");
  const absl::Status s = SaveObj(nowhere, UnitCube());
  EXPECT_EQ(s.code(), StatusCode::kInvalidArgument);
  EXPECT_TRUE(Contains(s.message(), nowhere)) << s;
}

// ---------------------------------------------------------------------------
// Malformed files.

TEST(MeshIoTest, TruncatedBinaryStl) {
  const std::string path = TempPath("truncated.stl");
  ASSERT_TRUE(SaveBinaryStl(path, UnitCube()).ok());
  std::string bytes = ReadString(path);
  bytes.resize(bytes.size() - 30);
  WriteString(path, bytes);
  const absl::StatusOr<TriangleMesh> mesh = LoadStl(path);
  ExpectError(mesh.status(), StatusCode::kInvalidArgument, path,
              "byte offset " + std::to_string(bytes.size()));
  EXPECT_TRUE(Contains(mesh.status().message(), "truncated")) << mesh.status();

  // The same with a header that starts with "solid".
  std::string solid = BinaryStl(UnitCube());
  solid.resize(solid.size() - 7);
  ExpectError(ParseStl(solid, "solid_trunc.stl").status(), StatusCode::kInvalidArgument,
              "solid_trunc.stl", "truncated");
  // Too short for even the header.
  ExpectError(ParseStl(std::string(40, '\x01'), "short.stl").status(), StatusCode::kInvalidArgument,
              "short.stl", "byte offset 40");
}

TEST(MeshIoTest, BadObjNumberNamesTheLine) {
  const std::string path = TempPath("bad_number.obj");
  WriteString(path, "v 0 0 0\nv 1 0 0\nv 0 1.5.2 0\nf 1 2 3\n");
  const absl::Status s = LoadObj(path).status();
  ExpectError(s, StatusCode::kInvalidArgument, path, "line 3");
  EXPECT_TRUE(Contains(s.message(), "1.5.2")) << s;

  ExpectError(ParseObj("v 0 0\n", "short.obj").status(), StatusCode::kInvalidArgument, "short.obj",
              "line 1");
  ExpectError(ParseObj("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 x\n", "badidx.obj").status(),
              StatusCode::kInvalidArgument, "badidx.obj", "line 4");
  ExpectError(ParseObj("v 0 0 1e999\n", "huge.obj").status(), StatusCode::kInvalidArgument,
              "huge.obj", "line 1");
}

TEST(MeshIoTest, ObjFaceIndexOutOfRange) {
  const std::string path = TempPath("out_of_range.obj");
  WriteString(path, "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\nf 1 2 9\n");
  const absl::Status s = LoadObj(path).status();
  ExpectError(s, StatusCode::kInvalidArgument, path, "line 5");
  EXPECT_TRUE(Contains(s.message(), "out of range")) << s;

  const std::string three = "v 0 0 0\nv 1 0 0\nv 0 1 0\n";
  ExpectError(ParseObj(three + "f 1 2 -4\n", "neg.obj").status(), StatusCode::kInvalidArgument,
              "neg.obj", "line 4");
  ExpectError(ParseObj(three + "f 0 1 2\n", "zero.obj").status(), StatusCode::kInvalidArgument,
              "zero.obj", "line 4");
  ExpectError(ParseObj(three + "f 1 2\n", "two.obj").status(), StatusCode::kInvalidArgument,
              "two.obj", "line 4");
  ExpectError(ParseObj(three + "f 1 2 99999999999999999999\n", "big.obj").status(),
              StatusCode::kInvalidArgument, "big.obj", "line 4");
}

TEST(MeshIoTest, NanVertex) {
  const std::string path = TempPath("nan.obj");
  WriteString(path, "v 0 0 0\nv nan 0 0\nv 0 1 0\nf 1 2 3\n");
  ExpectError(LoadObj(path).status(), StatusCode::kInvalidArgument, path, "line 2");
  ExpectError(ParseObj("v 0 0 0\nv 1 0 0\nv 0 -inf 0\nf 1 2 3\n", "inf.obj").status(),
              StatusCode::kInvalidArgument, "inf.obj", "line 3");

  // Binary STL: the first vertex's x sits at byte 84 + 12.
  std::string stl = BinaryStl(UnitCube());
  const float nan = std::numeric_limits<float>::quiet_NaN();
  std::string nan_bytes;
  PutLE<float>(&nan_bytes, nan);
  stl.replace(96, 4, nan_bytes);
  ExpectError(ParseStl(stl, "nan.stl").status(), StatusCode::kInvalidArgument, "nan.stl",
              "byte offset 96");

  std::string ply = AsciiPlyCube();
  ply.replace(ply.find("end_header\n0 0 0") + 11, 1, "nan");
  ExpectError(ParsePly(ply, "nan.ply").status(), StatusCode::kInvalidArgument, "nan.ply",
              "line 12");

  std::string stl_text = AsciiStl(UnitCube());
  stl_text.replace(stl_text.find("vertex ") + 7, 1, "inf");
  ExpectError(ParseStl(stl_text, "inf.stl").status(), StatusCode::kInvalidArgument, "inf.stl",
              "line 4");
}

TEST(MeshIoTest, PlyHeaderLiesAboutCounts) {
  // Ascii: far more vertices than the body could hold; named at the header line.
  std::string ascii = AsciiPlyCube();
  ascii.replace(ascii.find("vertex 8"), 8, "vertex 1000000000000");
  const std::string path = TempPath("lying.ply");
  WriteString(path, ascii);
  ExpectError(LoadPly(path).status(), StatusCode::kInvalidArgument, path, "line 4");

  // Ascii: a few more rows than present: runs off the end of the body.
  std::string ascii_more = AsciiPlyCube();
  ascii_more.replace(ascii_more.find("face 6"), 6, "face 7");
  const absl::Status more = ParsePly(ascii_more, "more.ply").status();
  ExpectError(more, StatusCode::kInvalidArgument, "more.ply", "line");
  EXPECT_TRUE(Contains(more.message(), "end of file")) << more;

  // Binary: huge element counts, one for each way of lying.
  std::string be = BinaryBePlyCube();
  be.replace(be.find("face 6"), 6, "face 4000000000");
  ExpectError(ParsePly(be, "be.ply").status(), StatusCode::kInvalidArgument, "be.ply", "line 7");
  std::string le = BinaryLePlyCube();
  le.replace(le.find("vertex 8"), 8, "vertex 18446744073709551615");
  ExpectError(ParsePly(le, "le.ply").status(), StatusCode::kInvalidArgument, "le.ply", "line 3");
  std::string le_over = BinaryLePlyCube();
  le_over.replace(le_over.find("vertex 8"), 8, "vertex 99999999999999999999999");
  ExpectError(ParsePly(le_over, "over.ply").status(), StatusCode::kInvalidArgument, "over.ply",
              "line 3");

  // Binary: a list count far beyond the file, named by its byte offset.
  std::string list = BinaryLePlyCube();
  const size_t body = list.find("end_header\n") + 11;
  const size_t first_count = body + 8 * (4 + 3 * 8 + 2);
  std::string count_bytes;
  PutLE<int32_t>(&count_bytes, 1 << 30);
  list.replace(first_count, 4, count_bytes);
  ExpectError(ParsePly(list, "list.ply").status(), StatusCode::kInvalidArgument, "list.ply",
              "byte offset " + std::to_string(first_count));

  // Binary: truncated body.
  std::string cut = BinaryLePlyCube();
  cut.resize(cut.size() - 20);
  ExpectError(ParsePly(cut, "cut.ply").status(), StatusCode::kInvalidArgument, "cut.ply",
              "byte offset");
}

TEST(MeshIoTest, PlyFaceIndexOutOfRange) {
  std::string be = BinaryBePlyCube();
  const size_t body = be.find("end_header\n") + 11;
  const size_t first_index = body + 8 * 12 + 1;
  std::string idx;
  PutBE<int32_t>(&idx, 8);
  be.replace(first_index, 4, idx);
  const absl::Status s = ParsePly(be, "range.ply").status();
  ExpectError(s, StatusCode::kInvalidArgument, "range.ply",
              "byte offset " + std::to_string(first_index));
  EXPECT_TRUE(Contains(s.message(), "out of range")) << s;

  std::string ascii = AsciiPlyCube();
  ascii.replace(ascii.rfind("4 4 5 7 6"), 9, "4 4 5 7 -1");
  ExpectError(ParsePly(ascii, "neg.ply").status(), StatusCode::kInvalidArgument, "neg.ply",
              "line 25");
}

TEST(MeshIoTest, PlyMalformedHeaders) {
  const std::string cube = AsciiPlyCube();
  auto with = [&](const std::string& from, const std::string& to) {
    std::string s = cube;
    s.replace(s.find(from), from.size(), to);
    return s;
  };
  ExpectError(ParsePly(with("ply\n", "plx\n"), "magic.ply").status(), StatusCode::kInvalidArgument,
              "magic.ply", "line 1");
  ExpectError(ParsePly(with("ascii", "utf8"), "fmt.ply").status(), StatusCode::kInvalidArgument,
              "fmt.ply", "line 2");
  ExpectError(ParsePly(with("end_header\n", "end_headr\n"), "end.ply").status(),
              StatusCode::kInvalidArgument, "end.ply", "line 11");
  ExpectError(ParsePly(with("property float z", "property float w"), "noz.ply").status(),
              StatusCode::kInvalidArgument, "noz.ply", "line 4");
  ExpectError(ParsePly(with("uchar red", "half red"), "type.ply").status(),
              StatusCode::kInvalidArgument, "type.ply", "line 8");
  ExpectError(ParsePly(with("vertex_indices", "corners"), "noidx.ply").status(),
              StatusCode::kInvalidArgument, "noidx.ply", "line 9");
  ExpectError(ParsePly("ply\nformat ascii 1.0\nelement vertex 1\n", "noend.ply").status(),
              StatusCode::kInvalidArgument, "noend.ply", "end_header");
  ExpectError(ParsePly(with("4 0 4 6 2", "2 0 4"), "twoidx.ply").status(),
              StatusCode::kInvalidArgument, "twoidx.ply", "line 20");
  ExpectError(ParsePly(with("200\n", "2x0\n"), "badval.ply").status(), StatusCode::kInvalidArgument,
              "badval.ply", "line 12");
  // Skipped properties are checked for being numbers, not for their range.
  EXPECT_TRUE(ParsePly(with("200\n", "300\n"), "range.ply").ok());
}

TEST(MeshIoTest, MissingFile) {
  const std::string path = TempPath("does_not_exist.obj");
  for (const absl::Status& s :
       {LoadObj(path).status(), LoadStl(path).status(), LoadPly(path).status(),
        LoadMesh(path).status(), LoadPointCloudPly(path).status()}) {
    ExpectError(s, StatusCode::kNotFound, path, "no such file");
  }
  // A directory is not a mesh.
  ExpectError(LoadObj(::testing::TempDir()).status(), StatusCode::kInvalidArgument,
              ::testing::TempDir(), "not a regular file");
}

TEST(MeshIoTest, EmptyFile) {
  for (const std::string ext : {"obj", "stl", "ply"}) {
    const std::string path = TempPath("empty." + ext);
    WriteString(path, "");
    ExpectError(LoadMesh(path).status(), StatusCode::kInvalidArgument, path, "empty file");
  }
  ExpectError(LoadPointCloudPly(TempPath("empty.ply")).status(), StatusCode::kInvalidArgument,
              TempPath("empty.ply"), "empty file");
  // Files with content but no faces.
  ExpectError(ParseObj("# nothing\nv 0 0 0\n", "nofaces.obj").status(),
              StatusCode::kInvalidArgument, "nofaces.obj", "no faces");
  ExpectError(ParseStl("solid x\nendsolid x\n", "nofacets.stl").status(),
              StatusCode::kInvalidArgument, "nofacets.stl", "no facets");
  std::string zero(80, ' ');
  PutLE<uint32_t>(&zero, 0);
  ExpectError(ParseStl(zero, "zero.stl").status(), StatusCode::kInvalidArgument, "zero.stl",
              "byte offset 80");
  std::string ply = AsciiPlyCube();
  ply.replace(ply.find("face 6"), 6, "face 0");
  ExpectError(ParsePly(ply, "noface.ply").status(), StatusCode::kInvalidArgument, "noface.ply",
              "no faces");
}

TEST(MeshIoTest, UnknownFormat) {
  const std::string path = TempPath("cube.xyz");
  WriteString(path, CubeObj());
  ExpectError(LoadMesh(path).status(), StatusCode::kInvalidArgument, path, "unknown mesh format");
  ExpectError(LoadMesh(TempPath("noext")).status(), StatusCode::kInvalidArgument, "noext",
              "unknown mesh format");
}

TEST(MeshIoTest, AsciiStlErrorsNameTheLine) {
  const std::string good = AsciiStl(UnitCube());
  std::string cut = good.substr(0, good.find("endloop", good.size() / 2));
  ExpectError(ParseStl(cut, "cut.stl").status(), StatusCode::kInvalidArgument, "cut.stl",
              "end of file");
  std::string bad = good;
  bad.replace(bad.find("outer loop"), 10, "outer lop");
  ExpectError(ParseStl(bad, "bad.stl").status(), StatusCode::kInvalidArgument, "bad.stl", "line 3");
  std::string num = good;
  num.replace(num.find("vertex 1"), 8, "vertex 1,5");
  ExpectError(ParseStl(num, "num.stl").status(), StatusCode::kInvalidArgument, "num.stl", "line");
}

// Deterministic mutations of every good file: each parse either succeeds
// with a valid mesh or fails with InvalidArgument; none crashes.
TEST(MeshIoTest, MutatedFilesNeverCrash) {
  struct Case {
    std::string name;
    std::string data;
    absl::StatusOr<TriangleMesh> (*parse)(const std::string&, const std::string&);
  };
  const std::vector<Case> cases = {
      {"m.obj", CubeObj(), &ParseObj},
      {"m.stl", AsciiStl(UnitCube()), &ParseStl},
      {"b.stl", BinaryStl(UnitCube()), &ParseStl},
      {"a.ply", AsciiPlyCube(), &ParsePly},
      {"le.ply", BinaryLePlyCube(), &ParsePly},
      {"be.ply", BinaryBePlyCube(), &ParsePly},
  };
  Rng rng(2024);
  const char kInteresting[] = {'\0', '\n', ' ', '-', '9', '/', '.', 'e', '\xff', '\x7f'};
  int ok = 0, failed = 0;
  for (const Case& c : cases) {
    for (int trial = 0; trial < 300; ++trial) {
      std::string data = c.data;
      const int kind = static_cast<int>(rng.UniformInt(0, 2));
      if (kind == 0) {
        data.resize(static_cast<size_t>(rng.UniformInt(0, static_cast<int64_t>(data.size()))));
      } else {
        const int flips = static_cast<int>(rng.UniformInt(1, 4));
        for (int i = 0; i < flips; ++i) {
          const size_t at = static_cast<size_t>(rng.UniformInt(0, data.size() - 1));
          data[at] = kind == 1 ? static_cast<char>(rng.UniformInt(0, 255))
                               : kInteresting[rng.UniformInt(0, sizeof(kInteresting) - 1)];
        }
      }
      const absl::StatusOr<TriangleMesh> mesh = c.parse(data, c.name);
      if (mesh.ok()) {
        ExpectValidMesh(*mesh);
        ++ok;
      } else {
        EXPECT_EQ(mesh.status().code(), StatusCode::kInvalidArgument) << mesh.status();
        EXPECT_TRUE(Contains(mesh.status().message(), c.name)) << mesh.status();
        ++failed;
      }
    }
  }
  EXPECT_GT(ok, 0);
  EXPECT_GT(failed, 0);
}

}  // namespace
}  // namespace scn
