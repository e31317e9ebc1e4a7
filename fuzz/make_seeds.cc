// Writes the seed corpus for the fuzz targets: small valid inputs made by
// the project's own writers (mesh, cloud, model-file and shard writers), plus
// a few hand-made text forms the writers do not emit (ASCII STL, OBJ with
// relative and v/vt/vn indices, ASCII/binary PCD, CSV/JSON pose lists).
//   fuzz_make_seeds OUT_DIR     writes OUT_DIR/<target>/seed_*
// Deterministic: the same bytes on every run.
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "core/geometry/mesh_io.h"
#include "core/model/model_file.h"
#include "core/world/dataset.h"
#include "scn/collision/v1/collision_service.pb.h"

namespace fs = std::filesystem;

namespace {

std::string ReadAll(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
}

void Write(const fs::path& path, const std::string& bytes) {
  fs::create_directories(path.parent_path());
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  if (!out) {
    std::fprintf(stderr, "cannot write %s\n", path.c_str());
    std::exit(1);
  }
}

void Must(const absl::Status& s) {
  if (!s.ok()) {
    std::fprintf(stderr, "%s\n", s.ToString().c_str());
    std::exit(1);
  }
}

// The bytes one of the project's writers puts in `file`.
template <typename Save>
std::string Written(const fs::path& file, Save save) {
  Must(save(file.string()));
  return ReadAll(file);
}

// A tetrahedron: 4 vertices, 4 faces, consistently oriented.
scn::TriangleMesh Tetrahedron() {
  scn::TriangleMesh m;
  m.vertices.resize(4, 3);
  m.vertices << 0, 0, 0, 0.1, 0, 0, 0, 0.1, 0, 0, 0, 0.1;
  m.faces.resize(4, 3);
  m.faces << 0, 2, 1, 0, 1, 3, 0, 3, 2, 1, 2, 3;
  return m;
}

scn::PointCloud SmallCloud(int n) {
  scn::PointCloud c(n, 3);
  for (int i = 0; i < n; ++i) c.row(i) << 0.01f * i, -0.02f * i, 0.5f + 0.001f * i;
  return c;
}

// A model small enough to fuzz quickly but valid for LoadModelFromFile.
scn::ModelConfig TinyConfig() {
  scn::ModelConfig c;
  c.name = "tiny";
  c.scene_point_mlp = {4};
  c.scene_conv1 = 4;
  c.scene_conv2 = 4;
  c.sa1 = {8, 0.02, 4, {4}};
  c.sa2 = {4, 0.04, 4, {4}};
  c.sa3_mlp = {4};
  c.object_fc = {4};
  c.classifier = {4};
  c.object_points = 16;
  c.scene_points = 64;
  return c;
}

scn::PairSample SmallPair(uint64_t index) {
  scn::PairSample p;
  p.pair_index = index;
  p.seed = 7 + index;
  p.scene_cloud_M = SmallCloud(6);
  p.object_cloud_Q = SmallCloud(4);
  p.object_mesh_Q = Tetrahedron();
  p.object_category = scn::ShapeCategory::kMug;
  p.object_name = "mug_0";
  p.num_scene_objects = 1;
  p.poses.resize(2, 7);
  p.poses << 0.1f, 0.2f, 0.3f, 1, 0, 0, 0, -0.1f, 0, 0.05f, 0, 1, 0, 0;
  p.labels = {1, 0};
  if (index % 2 == 1) p.scene_meshes_M.push_back(Tetrahedron());
  return p;
}

std::string Floats(const std::vector<float>& v) {
  return std::string(reinterpret_cast<const char*>(v.data()), v.size() * sizeof(float));
}

}  // namespace

int main(int argc, char** argv) {
  if (argc != 2) {
    std::fprintf(stderr, "usage: %s OUT_DIR\n", argv[0]);
    return 2;
  }
  const fs::path out = argv[1];
  const fs::path tmp = out / ".tmp";
  fs::create_directories(tmp);
  const scn::TriangleMesh mesh = Tetrahedron();

  // Meshes, as the project writes them.
  Write(out / "fuzz_obj/seed_written.obj",
        Written(tmp / "m.obj", [&](const std::string& p) { return scn::SaveObj(p, mesh); }));
  Write(out / "fuzz_obj/seed_forms.obj",
        "# relative indices, texture and normal forms, a quad\n"
        "v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\nvt 0 0\nvn 0 0 1\n"
        "f -4/1/1 -3/1/1 -2/1/1 -1/1/1\nf 1//1 2//1 3//1\ng other\nusemtl none\n");
  Write(out / "fuzz_stl/seed_binary.stl",
        Written(tmp / "m.stl", [&](const std::string& p) { return scn::SaveBinaryStl(p, mesh); }));
  Write(out / "fuzz_stl/seed_ascii.stl",
        "solid t\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\nvertex 0 1 0\n"
        "endloop\nendfacet\nendsolid t\n");
  Write(out / "fuzz_ply_mesh/seed_binary_le.ply",
        Written(tmp / "m.ply", [&](const std::string& p) { return scn::SavePly(p, mesh); }));
  Write(out / "fuzz_ply_mesh/seed_ascii.ply",
        "ply\nformat ascii 1.0\nelement vertex 3\nproperty double x\nproperty double y\n"
        "property double z\nelement face 1\nproperty list uchar int vertex_indices\nend_header\n"
        "0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n");

  // Clouds.
  Write(out / "fuzz_ply_cloud/seed_written.ply", Written(tmp / "c.ply", [](const std::string& p) {
          return scn::SavePointCloudPly(p, SmallCloud(5));
        }));
  const std::string pcd_head =
      "# .PCD v0.7\nVERSION 0.7\nFIELDS x y z rgb\nSIZE 4 4 4 4\nTYPE F F F U\nCOUNT 1 1 1 1\n"
      "WIDTH 3\nHEIGHT 1\nVIEWPOINT 0 0 0 1 0 0 0\nPOINTS 3\n";
  Write(out / "fuzz_pcd_cloud/seed_ascii.pcd",
        pcd_head + "DATA ascii\n0 0 0 1\n0.1 0.2 0.3 2\nnan nan nan 3\n");
  std::vector<float> pcd_body = {0, 0, 0, 0, 0.1f, 0.2f, 0.3f, 0, 1, 2, 3, 0};
  Write(out / "fuzz_pcd_cloud/seed_binary.pcd", pcd_head + "DATA binary\n" + Floats(pcd_body));

  // Pose lists: the first byte picks CSV (even) or JSON (odd).
  Write(out / "fuzz_pose_rows/seed_csv",
        std::string("\0", 1) + "# poses\ntx,ty,tz,qw,qx,qy,qz\n0.1,0.2,0.3,1,0,0,0\n"
                                "1 0 0 0 1 0 0 0 1 0.5 0.5 0.5\n");
  Write(out / "fuzz_pose_rows/seed_json",
        "\1{\"poses\": [[0, 0, 0, 1, 0, 0, 0], [1, 0, 0, 0, 0, 1, 0, 0.2, 0, 0, 1, 0.3, 0, 0, "
        "0, 1]]}");

  // Validation: identity poses (also read as 24 cloud points).
  std::vector<float> poses;
  for (int i = 0; i < 2; ++i)
    for (float v : {1.f, 0.f, 0.f, 0.f, 1.f, 0.f, 0.f, 0.f, 1.f, 0.1f * i, 0.f, 0.f})
      poses.push_back(v);
  Write(out / "fuzz_validate/seed_identity", Floats(poses));

  // Model file: the first byte picks raw (even) or CRC-resealed (odd) mode.
  const std::string model = scn::SerializeModelFile(scn::RandomModelFile(TinyConfig(), 3));
  if (!scn::LoadModelFromFile(*scn::ParseModelFile(model), "seed").ok()) {
    std::fprintf(stderr, "tiny model seed does not load\n");
    return 1;
  }
  Write(out / "fuzz_model_file/seed_raw", std::string("\0", 1) + model);
  Write(out / "fuzz_model_file/seed_resealed", std::string("\1", 1) + model);

  // Dataset: one shard of three pairs, and single uncompressed records.
  Write(out / "fuzz_shard/seed_three_pairs.scnd",
        Written(tmp / "s.scnd", [](const std::string& p) {
          scn::ShardWriter writer(p, 3);
          for (uint64_t i = 0; i < 3; ++i) writer.Add(SmallPair(i));
          return writer.Close();
        }));
  Write(out / "fuzz_pair_record/seed_pair", scn::EncodePair(SmallPair(0)));
  Write(out / "fuzz_pair_record/seed_pair_with_meshes", scn::EncodePair(SmallPair(1)));

  // Service requests: the first byte picks the message (0 query, 1 scene
  // upload, 2 object upload), the rest is its wire encoding.
  namespace v1 = scn::collision::v1;
  const std::vector<float> identity = {1, 0, 0, 0, 1, 0, 0, 0, 1, 0, 0, 0.1f};
  {
    v1::QueryRequest q;
    q.set_request_id(7);
    q.set_scene_id("scene:1");
    q.set_threshold(0.5f);
    q.mutable_poses()->set_object_id("object:1");
    for (float v : poses) q.mutable_poses()->add_poses(v);
    Write(out / "fuzz_proto_codec/seed_pose_query", std::string("\0", 1) + q.SerializeAsString());
  }
  {
    v1::QueryRequest q;
    q.set_scene_id("scene:1");
    v1::RobotQuery* r = q.mutable_robot();
    for (int c = 0; c < 2; ++c)
      for (double v : {0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785}) r->add_joints(v + 0.1 * c);
    r->add_openings(0.04);
    for (float v : identity) r->add_x_wb(v);
    r->set_attached_object_id("object:1");
    for (float v : identity) r->add_x_ho(v);
    r->set_return_links(true);
    Write(out / "fuzz_proto_codec/seed_robot_query", std::string("\0", 1) + q.SerializeAsString());
  }
  {
    v1::UploadSceneRequest u;
    for (float v : poses) u.add_points(v);
    for (float v : identity) u.add_x_wm(v);
    u.set_checker("learned");
    Write(out / "fuzz_proto_codec/seed_scene_upload", std::string("\1", 1) + u.SerializeAsString());
    v1::UploadObjectRequest o;
    for (float v : poses) o.add_points(v);
    o.set_total_points(8);
    Write(out / "fuzz_proto_codec/seed_object_upload", std::string("\2", 1) + o.SerializeAsString());
  }

  fs::remove_all(tmp);
  std::printf("seeds written to %s\n", out.c_str());
  return 0;
}
