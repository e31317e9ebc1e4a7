#include "core/world/shapes.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <filesystem>
#include <fstream>
#include <map>
#include <numeric>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/geometry/mesh_io.h"
#include "core/geometry/mesh_properties.h"
#include "core/geometry/pose.h"

namespace scn {
namespace {

constexpr int kSeedsPerCategory = 20;

std::vector<ShapeCategory> AllProcedural() {
  std::vector<ShapeCategory> out;
  for (int i = 0; i < kNumProceduralCategories; ++i) out.push_back(static_cast<ShapeCategory>(i));
  return out;
}

double SignedVolume(const TriangleMesh& mesh, const std::vector<int>& faces) {
  double v = 0;
  for (int f : faces) {
    const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Vec3 b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Vec3 c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    v += a.dot(b.cross(c)) / 6.0;
  }
  return v;
}

int Find(std::vector<int>& parent, int x) {
  while (parent[x] != x) x = parent[x] = parent[parent[x]];
  return x;
}

// Every shell closed (each undirected edge in exactly two faces), winding
// consistent (each directed edge once, its reverse once), every vertex used,
// and each shell enclosing positive volume (outward faces).
testing::AssertionResult IsClosedOutward(const TriangleMesh& mesh, int* num_shells) {
  const int nv = static_cast<int>(mesh.num_vertices());
  if (mesh.num_faces() == 0) return testing::AssertionFailure() << "no faces";
  if (!mesh.vertices.allFinite()) return testing::AssertionFailure() << "non-finite vertex";
  std::map<std::pair<int, int>, int> undirected, directed;
  std::vector<int> parent(nv);
  std::iota(parent.begin(), parent.end(), 0);
  std::vector<bool> used(nv, false);
  for (int f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.faces(f, k), b = mesh.faces(f, (k + 1) % 3);
      if (a < 0 || a >= nv) return testing::AssertionFailure() << "bad index in face " << f;
      if (a == b) return testing::AssertionFailure() << "repeated vertex in face " << f;
      used[a] = true;
      ++undirected[{std::min(a, b), std::max(a, b)}];
      ++directed[{a, b}];
      parent[Find(parent, a)] = Find(parent, b);
    }
  }
  for (const auto& [edge, count] : undirected) {
    if (count != 2) {
      return testing::AssertionFailure()
             << "edge (" << edge.first << ", " << edge.second << ") is in " << count << " faces";
    }
  }
  for (const auto& [edge, count] : directed) {
    if (count != 1 || directed.count({edge.second, edge.first}) != 1) {
      return testing::AssertionFailure()
             << "inconsistent winding at edge (" << edge.first << ", " << edge.second << ")";
    }
  }
  for (int v = 0; v < nv; ++v) {
    if (!used[v]) return testing::AssertionFailure() << "vertex " << v << " unused";
  }
  std::map<int, std::vector<int>> shell_faces;
  for (int f = 0; f < mesh.num_faces(); ++f) {
    shell_faces[Find(parent, mesh.faces(f, 0))].push_back(f);
  }
  for (const auto& [root, faces] : shell_faces) {
    const double volume = SignedVolume(mesh, faces);
    if (!(volume > 0)) {
      return testing::AssertionFailure()
             << "shell of " << faces.size() << " faces has volume " << volume;
    }
  }
  *num_shells = static_cast<int>(shell_faces.size());
  return testing::AssertionSuccess();
}

double LongestSide(const TriangleMesh& mesh) {
  return (mesh.vertices.colwise().maxCoeff() - mesh.vertices.colwise().minCoeff()).maxCoeff();
}

TEST(ShapeCategoryTest, NamesRoundTrip) {
  for (int i = 0; i <= static_cast<int>(ShapeCategory::kUser); ++i) {
    const auto category = static_cast<ShapeCategory>(i);
    absl::StatusOr<ShapeCategory> parsed = CategoryFromName(CategoryName(category));
    ASSERT_TRUE(parsed.ok()) << parsed.status();
    EXPECT_EQ(*parsed, category);
  }
  EXPECT_EQ(CategoryFromName("teapot").status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(CategoryFromName("").status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ShapeBuildingBlocksTest, BoxCylinderTubeAreClosed) {
  int shells = 0;
  const TriangleMesh box = MakeBoxMesh(Vec3(0.1, 0.2, 0.3));
  ASSERT_TRUE(IsClosedOutward(box, &shells));
  EXPECT_NEAR(ComputeVolume(box), 0.006, 1e-12);

  const int n = 24;
  const double r = 0.05, h = 0.1;
  const TriangleMesh cyl = RevolveProfile(
      {Eigen::Vector2d(0, 0), Eigen::Vector2d(r, 0), Eigen::Vector2d(r, h), Eigen::Vector2d(0, h)},
      n);
  ASSERT_TRUE(IsClosedOutward(cyl, &shells));
  EXPECT_EQ(cyl.num_faces(), 4 * n);
  // Exact volume of the inscribed regular n-gon prism.
  EXPECT_NEAR(ComputeVolume(cyl), 0.5 * n * r * r * std::sin(2 * M_PI / n) * h, 1e-12);

  std::vector<Vec3> arc, loop;
  for (int k = 0; k < 12; ++k) {
    const double a = M_PI * k / 11;
    arc.emplace_back(0.05 * std::cos(a), 0.02 * k, 0.05 * std::sin(a));  // helix-like, non-planar
    const double b = 2 * M_PI * k / 12;
    loop.emplace_back(0.05 * std::cos(b), 0.05 * std::sin(b), 0.0);
  }
  const TriangleMesh tube = SweepTube(arc, 0.005, 8, /*closed_loop=*/false);
  ASSERT_TRUE(IsClosedOutward(tube, &shells));
  const TriangleMesh torus = SweepTube(loop, 0.01, 10, /*closed_loop=*/true);
  ASSERT_TRUE(IsClosedOutward(torus, &shells));
  // Pappus: 2 pi R * pi r^2, less the faceting (12 x 10 facets lose ~10%).
  const double ideal = 2 * M_PI * 0.05 * M_PI * 1e-4;
  EXPECT_GT(ComputeVolume(torus), 0.85 * ideal);
  EXPECT_LT(ComputeVolume(torus), ideal);

  const TriangleMesh merged = MergeMeshes({box, cyl, torus});
  ASSERT_TRUE(IsClosedOutward(merged, &shells));
  EXPECT_EQ(shells, 3);
}

class ShapeCategoryParamTest : public testing::TestWithParam<ShapeCategory> {};

TEST_P(ShapeCategoryParamTest, ClosedSizedAndStable) {
  const ShapeCategory category = GetParam();
  int min_tris = 1 << 30, max_tris = 0;
  double min_side = 1e9, max_side = 0;
  double sum_tris = 0;
  for (uint64_t seed = 1; seed <= kSeedsPerCategory; ++seed) {
    SCOPED_TRACE(testing::Message() << CategoryName(category) << " seed " << seed);
    absl::StatusOr<std::shared_ptr<const ObjectModel>> made = MakeProceduralObject(category, seed);
    ASSERT_TRUE(made.ok()) << made.status();
    const ObjectModel& obj = **made;
    EXPECT_EQ(obj.category, category);
    EXPECT_EQ(obj.seed, seed);
    EXPECT_EQ(obj.name.rfind(std::string(CategoryName(category)) + "-", 0), 0u) << obj.name;
    EXPECT_TRUE(obj.source_path.empty());

    const TriangleMesh& mesh = obj.mesh_O;
    int shells = 0;
    ASSERT_TRUE(IsClosedOutward(mesh, &shells));
    if (category == ShapeCategory::kMug) {
      EXPECT_EQ(shells, 2);
    } else if (category == ShapeCategory::kUnion) {
      EXPECT_GE(shells, 2);
      EXPECT_LE(shells, 4);
    } else {
      EXPECT_EQ(shells, 1);
    }
    EXPECT_GT(ComputeVolume(mesh), 0);
    const double longest = LongestSide(mesh);
    EXPECT_GE(longest, 0.02);
    EXPECT_LE(longest, 0.30);
    min_side = std::min(min_side, longest);
    max_side = std::max(max_side, longest);
    EXPECT_GE(mesh.num_faces(), 12);
    EXPECT_LE(mesh.num_faces(), 3000);
    min_tris = std::min<int>(min_tris, mesh.num_faces());
    max_tris = std::max<int>(max_tris, mesh.num_faces());
    sum_tris += mesh.num_faces();

    // Object frame: origin at the centre of mass; bounds match the mesh.
    EXPECT_LT(ComputeCenterOfMass(mesh).norm(), 1e-9);
    const Aabb bounds = ComputeBounds(mesh);
    EXPECT_TRUE(bounds.min.isApprox(obj.bounds_O.min) && bounds.max.isApprox(obj.bounds_O.max));

    ASSERT_FALSE(obj.stable_poses.empty());
    double total = 0;
    for (size_t i = 0; i < obj.stable_poses.size(); ++i) {
      const StablePose& pose = obj.stable_poses[i];
      total += pose.probability;
      if (i > 0) {
        EXPECT_LE(pose.probability, obj.stable_poses[i - 1].probability);
      }
      EXPECT_TRUE(ValidateRotation(pose.X_TO.linear(), 1e-6).ok());
      const TriangleMesh on_table = TransformMesh(pose.X_TO, mesh);
      EXPECT_NEAR(on_table.vertices.col(2).minCoeff(), 0.0, 1e-9);
      // The centre of mass is above the table origin.
      EXPECT_NEAR(pose.X_TO.translation().head<2>().norm(), 0.0, 1e-9);
      EXPECT_GT(pose.X_TO.translation().z(), 0.0);
    }
    EXPECT_NEAR(total, 1.0, 1e-9);
  }
  std::printf(
      "[shapes] %-12s triangles min %4d mean %6.1f max %4d, longest side %.3f-%.3f m (%d seeds)\n",
      CategoryName(category), min_tris, sum_tris / kSeedsPerCategory, max_tris, min_side, max_side,
      kSeedsPerCategory);
}

TEST_P(ShapeCategoryParamTest, DeterministicAndVaried) {
  const ShapeCategory category = GetParam();
  for (uint64_t seed : {7ull, 123456789ull}) {
    auto a = MakeProceduralObject(category, seed);
    auto b = MakeProceduralObject(category, seed);
    ASSERT_TRUE(a.ok() && b.ok());
    // Bitwise-identical meshes and poses.
    EXPECT_TRUE((*a)->mesh_O.vertices == (*b)->mesh_O.vertices);
    EXPECT_TRUE((*a)->mesh_O.faces == (*b)->mesh_O.faces);
    ASSERT_EQ((*a)->stable_poses.size(), (*b)->stable_poses.size());
    for (size_t i = 0; i < (*a)->stable_poses.size(); ++i) {
      EXPECT_TRUE((*a)->stable_poses[i].X_TO.matrix() == (*b)->stable_poses[i].X_TO.matrix());
      EXPECT_EQ((*a)->stable_poses[i].probability, (*b)->stable_poses[i].probability);
    }
  }
  // Different seeds give different shapes: sizes all differ.
  std::set<std::vector<double>> extents;
  double lo = 1, hi = 0;
  for (uint64_t seed = 1; seed <= kSeedsPerCategory; ++seed) {
    Rng rng(seed);
    const TriangleMesh mesh = GenerateShapeMesh(category, rng);
    // Raw frame: base centre at the origin, z up.
    const Aabb box = ComputeBounds(mesh);
    EXPECT_NEAR(box.min.z(), 0.0, 1e-12);
    EXPECT_NEAR(box.center().head<2>().norm(), 0.0, 1e-12);
    const Eigen::RowVector3d e =
        mesh.vertices.colwise().maxCoeff() - mesh.vertices.colwise().minCoeff();
    extents.insert({e[0], e[1], e[2]});
    lo = std::min(lo, e.maxCoeff());
    hi = std::max(hi, e.maxCoeff());
  }
  EXPECT_EQ(extents.size(), static_cast<size_t>(kSeedsPerCategory));
  EXPECT_GT(hi - lo, 0.02) << CategoryName(category) << " sizes barely vary";
}

INSTANTIATE_TEST_SUITE_P(AllCategories, ShapeCategoryParamTest, testing::ValuesIn(AllProcedural()),
                         [](const testing::TestParamInfo<ShapeCategory>& info) {
                           return std::string(CategoryName(info.param));
                         });

TEST(ShapeLibraryTest, MostObjectsAreFiveToTwentyCentimetres) {
  int in_range = 0, total = 0;
  for (ShapeCategory category : AllProcedural()) {
    for (uint64_t seed = 1; seed <= kSeedsPerCategory; ++seed) {
      Rng rng(seed);
      const double longest = LongestSide(GenerateShapeMesh(category, rng));
      in_range += longest >= 0.05 && longest <= 0.20;
      ++total;
    }
  }
  std::printf("[shapes] %d of %d objects have their longest side in [5, 20] cm\n", in_range, total);
  EXPECT_GE(in_range, total * 6 / 10);
}

// Prints the per-object cost (mesh only, and the full object with centre
// of mass and stable poses; wall and CPU time) so regressions show in the
// log; no timing assertion, the machine is shared.
TEST(ShapeLibraryTest, GenerationCost) {
  constexpr int kPerCategory = 125;  // 1000 objects in all
  using Clock = std::chrono::steady_clock;
  const auto ms_since = [](Clock::time_point t) {
    return std::chrono::duration<double, std::milli>(Clock::now() - t).count();
  };
  const auto cpu_ms_since = [](std::clock_t t) {
    return 1000.0 * static_cast<double>(std::clock() - t) / CLOCKS_PER_SEC;
  };
  double total_ms = 0, total_cpu_ms = 0;
  for (ShapeCategory category : AllProcedural()) {
    auto t0 = Clock::now();
    for (int i = 0; i < kPerCategory; ++i) {
      Rng rng(1000 + i);
      const TriangleMesh mesh = GenerateShapeMesh(category, rng);
      ASSERT_FALSE(mesh.empty());
    }
    const double mesh_ms = ms_since(t0);
    t0 = Clock::now();
    const std::clock_t c0 = std::clock();
    for (int i = 0; i < kPerCategory; ++i) {
      auto obj = MakeProceduralObject(category, 1000 + i);
      ASSERT_TRUE(obj.ok()) << obj.status();
    }
    const double full_ms = ms_since(t0), full_cpu_ms = cpu_ms_since(c0);
    total_ms += full_ms;
    total_cpu_ms += full_cpu_ms;
    std::printf("[shapes] %-12s mesh %.3f ms, full object %.3f ms (cpu %.3f ms) per object\n",
                CategoryName(category), mesh_ms / kPerCategory, full_ms / kPerCategory,
                full_cpu_ms / kPerCategory);
  }
  const int count = kPerCategory * kNumProceduralCategories;
  std::printf("[shapes] %d mixed objects in %.0f ms: %.3f ms (cpu %.3f ms) per object\n", count,
              total_ms, total_ms / count, total_cpu_ms / count);
}

TriangleMesh Cube(double side, const Vec3& offset) {
  TriangleMesh mesh = MakeBoxMesh(Vec3::Constant(side));
  mesh.vertices.rowwise() += offset.transpose();
  return mesh;
}

TEST(MakeObjectFromMeshTest, CubeInCentreOfMassFrame) {
  auto made = MakeObjectFromMesh(Cube(0.1, Vec3(1, 2, 3)), "cube", "/data/cube.obj");
  ASSERT_TRUE(made.ok()) << made.status();
  const ObjectModel& obj = **made;
  EXPECT_EQ(obj.name, "cube");
  EXPECT_EQ(obj.category, ShapeCategory::kUser);
  EXPECT_EQ(obj.seed, 0u);
  EXPECT_EQ(obj.source_path, "/data/cube.obj");
  EXPECT_LT(ComputeCenterOfMass(obj.mesh_O).norm(), 1e-9);
  EXPECT_TRUE(obj.bounds_O.min.isApprox(Vec3::Constant(-0.05)));
  EXPECT_TRUE(obj.bounds_O.max.isApprox(Vec3::Constant(0.05)));
  ASSERT_EQ(obj.stable_poses.size(), 6u);
  for (const StablePose& pose : obj.stable_poses) {
    EXPECT_NEAR(pose.probability, 1.0 / 6, 1e-6);
    EXPECT_NEAR(TransformMesh(pose.X_TO, obj.mesh_O).vertices.col(2).minCoeff(), 0.0, 1e-9);
  }
}

TEST(MakeObjectFromMeshTest, InsideOutAndOpenMeshesAreRepaired) {
  TriangleMesh inverted = Cube(0.05, Vec3::Zero());
  inverted.faces.col(1).swap(inverted.faces.col(2));
  auto a = MakeObjectFromMesh(inverted, "inverted", "");
  ASSERT_TRUE(a.ok()) << a.status();
  EXPECT_GT(ComputeVolume((*a)->mesh_O), 0);

  // A cube without its top: the hull stands in for mass properties.
  TriangleMesh open = Cube(0.05, Vec3(0.3, 0, 0));
  TriangleMesh open_top;
  open_top.vertices = open.vertices;
  open_top.faces.resize(10, 3);
  open_top.faces << open.faces.topRows(2), open.faces.bottomRows(8);
  auto b = MakeObjectFromMesh(open_top, "open", "open.stl");
  ASSERT_TRUE(b.ok()) << b.status();
  EXPECT_LT((*b)->bounds_O.center().norm(), 1e-9);
  EXPECT_FALSE((*b)->stable_poses.empty());
}

TEST(MakeObjectFromMeshTest, RejectsBadMeshesNamingThePath) {
  auto huge = MakeObjectFromMesh(Cube(10.0, Vec3::Zero()), "huge", "/data/huge.obj");
  EXPECT_EQ(huge.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(huge.status().message().find("/data/huge.obj"), std::string::npos);
  EXPECT_NE(huge.status().message().find("metres"), std::string::npos);

  auto tiny = MakeObjectFromMesh(Cube(0.001, Vec3::Zero()), "tiny", "tiny.ply");
  EXPECT_EQ(tiny.status().code(), absl::StatusCode::kInvalidArgument);

  auto empty = MakeObjectFromMesh(TriangleMesh(), "empty", "empty.obj");
  EXPECT_EQ(empty.status().code(), absl::StatusCode::kInvalidArgument);
  EXPECT_NE(empty.status().message().find("empty.obj"), std::string::npos);

  TriangleMesh nan = Cube(0.1, Vec3::Zero());
  nan.vertices(3, 1) = std::nan("");
  EXPECT_EQ(MakeObjectFromMesh(nan, "nan", "nan.obj").status().code(),
            absl::StatusCode::kInvalidArgument);

  TriangleMesh flat = Cube(0.1, Vec3::Zero());
  flat.vertices.col(2).setZero();
  EXPECT_EQ(MakeObjectFromMesh(flat, "flat", "flat.obj").status().code(),
            absl::StatusCode::kInvalidArgument);
}

// A fresh directory under the test temp dir, removed at the end.
class TempDir {
 public:
  explicit TempDir(const std::string& tag)
      : path_(std::filesystem::path(testing::TempDir()) /
              ("scn_shapes_" + tag + "_" + std::to_string(::getpid()))) {
    std::filesystem::remove_all(path_);
    std::filesystem::create_directories(path_);
  }
  ~TempDir() {
    std::error_code ec;
    std::filesystem::remove_all(path_, ec);
  }
  std::string File(const std::string& name) const { return (path_ / name).string(); }
  std::string path() const { return path_.string(); }

 private:
  std::filesystem::path path_;
};

void WriteText(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

TEST(ObjectSourceTest, BadFileIsNamed) {
  TempDir dir("bad");
  ASSERT_TRUE(SaveObj(dir.File("cube.obj"), Cube(0.08, Vec3::Zero())).ok());
  WriteText(dir.File("bad.stl"), "this is not a mesh\n");
  ObjectSourceOptions options;
  options.objects_dir = dir.path();
  auto source = ObjectSource::Create(options);
  ASSERT_FALSE(source.ok());
  EXPECT_NE(source.status().message().find("bad.stl"), std::string::npos) << source.status();
}

TEST(ObjectSourceTest, UserMeshesAreSampled) {
  TempDir dir("good");
  ASSERT_TRUE(SaveObj(dir.File("Cube.OBJ"), Cube(0.08, Vec3(0.5, 0, 0))).ok());
  WriteText(dir.File("README.txt"), "not a mesh, ignored\n");
  ObjectSourceOptions options;
  options.objects_dir = dir.path();
  options.user_fraction = 1.0;
  auto source = ObjectSource::Create(options);
  ASSERT_TRUE(source.ok()) << source.status();
  EXPECT_EQ((*source)->num_user_objects(), 1u);
  Rng rng(3);
  for (int i = 0; i < 5; ++i) {
    auto obj = (*source)->Sample(rng);
    ASSERT_TRUE(obj.ok()) << obj.status();
    EXPECT_EQ((*obj)->name, "Cube");
    EXPECT_EQ((*obj)->category, ShapeCategory::kUser);
    EXPECT_EQ((*obj)->source_path, dir.File("Cube.OBJ"));
    EXPECT_LT(ComputeCenterOfMass((*obj)->mesh_O).norm(), 1e-9);
  }
}

TEST(ObjectSourceTest, MixesUserAndProcedural) {
  TempDir dir("mix");
  ASSERT_TRUE(SaveObj(dir.File("b.obj"), Cube(0.06, Vec3::Zero())).ok());
  ASSERT_TRUE(SaveObj(dir.File("a.obj"), Cube(0.04, Vec3::Zero())).ok());
  ObjectSourceOptions options;
  options.objects_dir = dir.path();
  options.user_fraction = 0.5;
  auto source = ObjectSource::Create(options);
  ASSERT_TRUE(source.ok()) << source.status();
  ASSERT_EQ((*source)->num_user_objects(), 2u);
  Rng rng(11);
  std::set<std::string> names;
  int user = 0;
  for (int i = 0; i < 40; ++i) {
    auto obj = (*source)->Sample(rng);
    ASSERT_TRUE(obj.ok()) << obj.status();
    user += (*obj)->category == ShapeCategory::kUser;
    names.insert((*obj)->name);
  }
  EXPECT_GT(user, 5);
  EXPECT_LT(user, 35);
  EXPECT_TRUE(names.count("a") && names.count("b"));
}

TEST(ObjectSourceTest, DirectoryErrors) {
  ObjectSourceOptions options;
  options.objects_dir = "/nonexistent/scn/objects";
  auto missing = ObjectSource::Create(options);
  ASSERT_FALSE(missing.ok());
  EXPECT_TRUE(missing.status().code() == absl::StatusCode::kNotFound ||
              missing.status().code() == absl::StatusCode::kInvalidArgument);
  EXPECT_NE(missing.status().message().find("/nonexistent/scn/objects"), std::string::npos);

  TempDir dir("empty");
  WriteText(dir.File("notes.txt"), "no meshes here\n");
  options.objects_dir = dir.path();
  EXPECT_EQ(ObjectSource::Create(options).status().code(), absl::StatusCode::kInvalidArgument);

  ObjectSourceOptions bad_fraction;
  bad_fraction.user_fraction = 1.5;
  EXPECT_EQ(ObjectSource::Create(bad_fraction).status().code(), absl::StatusCode::kInvalidArgument);
  ObjectSourceOptions bad_category;
  bad_category.categories = {ShapeCategory::kUser};
  EXPECT_EQ(ObjectSource::Create(bad_category).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(ObjectSourceTest, ProceduralSamplingIsDeterministicAndCoversCategories) {
  auto source = ObjectSource::Create(ObjectSourceOptions());
  ASSERT_TRUE(source.ok()) << source.status();
  EXPECT_EQ((*source)->num_user_objects(), 0u);
  Rng rng_a(5), rng_b(5);
  std::set<ShapeCategory> seen;
  for (int i = 0; i < 40; ++i) {
    auto a = (*source)->Sample(rng_a);
    auto b = (*source)->Sample(rng_b);
    ASSERT_TRUE(a.ok() && b.ok());
    EXPECT_EQ((*a)->name, (*b)->name);
    EXPECT_TRUE((*a)->mesh_O.vertices == (*b)->mesh_O.vertices);
    seen.insert((*a)->category);
  }
  EXPECT_EQ(seen.size(), static_cast<size_t>(kNumProceduralCategories));

  ObjectSourceOptions mugs;
  mugs.categories = {ShapeCategory::kMug};
  auto mug_source = ObjectSource::Create(mugs);
  ASSERT_TRUE(mug_source.ok());
  for (int i = 0; i < 5; ++i) {
    auto obj = (*mug_source)->Sample(rng_a);
    ASSERT_TRUE(obj.ok());
    EXPECT_EQ((*obj)->category, ShapeCategory::kMug);
    EXPECT_EQ((*obj)->name.rfind("mug-", 0), 0u);
  }
}

}  // namespace
}  // namespace scn
