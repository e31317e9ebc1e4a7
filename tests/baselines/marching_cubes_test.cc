#include "core/baselines/marching_cubes.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>
#include <utility>

#include "core/baselines/point_field.h"
#include "core/common/random.h"
#include "core/geometry/mesh_properties.h"
#include "tests/baselines/test_scene.h"

namespace scn::baselines {
namespace {

// Closed and consistently oriented: every directed edge appears once and
// its reverse once, so every undirected edge has exactly two faces.
::testing::AssertionResult IsClosedManifold(const TriangleMesh& mesh) {
  std::map<std::pair<int, int>, int> directed;
  for (int64_t f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) {
      const int a = mesh.faces(f, k), b = mesh.faces(f, (k + 1) % 3);
      if (a == b) return ::testing::AssertionFailure() << "face " << f << " repeats a vertex";
      if (++directed[{a, b}] > 1)
        return ::testing::AssertionFailure() << "directed edge " << a << "-" << b << " twice";
    }
  for (const auto& [e, n] : directed)
    if (directed.count({e.second, e.first}) == 0)
      return ::testing::AssertionFailure()
             << "edge " << e.first << "-" << e.second << " has one face";
  std::vector<char> used(mesh.num_vertices(), 0);
  for (int64_t f = 0; f < mesh.num_faces(); ++f)
    for (int k = 0; k < 3; ++k) used[mesh.faces(f, k)] = 1;
  for (int64_t v = 0; v < mesh.num_vertices(); ++v)
    if (!used[v]) return ::testing::AssertionFailure() << "vertex " << v << " unused";
  return ::testing::AssertionSuccess();
}

ScalarGrid Grid(int n, double pitch, const Vec3& origin) {
  ScalarGrid g;
  g.pitch = pitch;
  g.origin = origin;
  g.dims = Eigen::Vector3i(n, n, n);
  g.values.assign(g.num_nodes(), 1.0f);
  return g;
}

TEST(MarchingCubesTest, SphereIsClosedWithTheRightVolume) {
  const double r = 0.05, pitch = 0.004;
  ScalarGrid g = Grid(34, pitch, Vec3::Constant(-0.066));
  for (int k = 0; k < 34; ++k)
    for (int j = 0; j < 34; ++j)
      for (int i = 0; i < 34; ++i)
        g.values[g.Index(i, j, k)] = static_cast<float>(g.Node(i, j, k).norm() - r);
  const TriangleMesh mesh = MarchingCubes(g);
  ASSERT_GT(mesh.num_faces(), 1000);
  EXPECT_TRUE(IsClosedManifold(mesh));
  // A closed surface of genus 0: V - E + F = 2, E = 3F / 2.
  EXPECT_EQ(mesh.num_vertices() - mesh.num_faces() * 3 / 2 + mesh.num_faces(), 2);
  const double exact = 4.0 / 3.0 * M_PI * r * r * r;
  const double volume = ComputeVolume(mesh);  // positive: faces point out
  EXPECT_NEAR(volume / exact, 1.0, 0.02);
  for (int64_t v = 0; v < mesh.num_vertices(); ++v)
    EXPECT_NEAR(mesh.vertices.row(v).norm(), r, 0.1 * pitch);
}

TEST(MarchingCubesTest, EveryCaseAloneIsClosed) {
  // One cube with each of the 256 corner patterns, outside nodes around it.
  for (int mask = 1; mask < 255; ++mask) {
    ScalarGrid g = Grid(4, 1.0, Vec3::Zero());
    for (int c = 0; c < 8; ++c)
      if (mask & (1 << c)) g.values[g.Index(1 + (c & 1), 1 + ((c >> 1) & 1), 1 + (c >> 2))] = -1;
    const TriangleMesh mesh = MarchingCubes(g);
    EXPECT_TRUE(IsClosedManifold(mesh)) << "case " << mask;
    EXPECT_GT(ComputeVolume(mesh), 0) << "case " << mask;
  }
}

TEST(MarchingCubesTest, NoiseFieldIsClosedAndOriented) {
  // Random signs exercise the ambiguous faces between neighbouring cubes.
  Rng rng(5);
  for (int trial = 0; trial < 5; ++trial) {
    ScalarGrid g = Grid(12, 0.01, Vec3::Zero());
    for (int k = 1; k < 11; ++k)
      for (int j = 1; j < 11; ++j)
        for (int i = 1; i < 11; ++i)
          g.values[g.Index(i, j, k)] = static_cast<float>(rng.Uniform(-1.0, 1.0));
    const TriangleMesh mesh = MarchingCubes(g, 0.1f);
    ASSERT_GT(mesh.num_faces(), 0);
    EXPECT_TRUE(IsClosedManifold(mesh)) << "trial " << trial;
    EXPECT_GT(ComputeVolume(mesh), 0);
  }
}

TEST(MarchingCubesTest, PointFieldOfASphereCloud) {
  // 4,000 points on a 6 cm sphere, 5 mm balls on a 2.5 mm grid (fine
  // enough to resolve the 1 cm shell).
  const double R = 0.06;
  Rng rng(3);
  PointCloud cloud(4000, 3);
  for (int i = 0; i < 4000; ++i) {
    Vec3 d(rng.Normal(), rng.Normal(), rng.Normal());
    cloud.row(i) = (R * d.normalized()).cast<float>().transpose();
  }
  PointFieldOptions o;
  o.pitch = 0.0025;
  o.radius = 0.005;
  const double a = R + o.radius, b = R - o.radius;
  // Without fill: a hollow shell between radii R - r and R + r.
  o.fill_below = false;
  auto shell = BuildPointField(cloud, o);
  ASSERT_TRUE(shell.ok()) << shell.status();
  const TriangleMesh shell_mesh = MarchingCubes(*shell);
  EXPECT_TRUE(IsClosedManifold(shell_mesh));
  EXPECT_NEAR(ComputeVolume(shell_mesh) / (4.0 / 3.0 * M_PI * (a * a * a - b * b * b)), 1.0, 0.1);
  // With fill: everything below the upper hemisphere is solid, down to the
  // lowest point less r (the table-top assumption): a hemisphere on a
  // cylinder of radius R + r and height R + r.
  o.fill_below = true;
  auto filled = BuildPointField(cloud, o);
  ASSERT_TRUE(filled.ok()) << filled.status();
  const TriangleMesh mesh = MarchingCubes(*filled);
  EXPECT_TRUE(IsClosedManifold(mesh));
  const double expected = 2.0 / 3.0 * M_PI * a * a * a + M_PI * a * a * a;
  EXPECT_NEAR(ComputeVolume(mesh) / expected, 1.0, 0.06);
}

TEST(MarchingCubesTest, OccupancyGridsAreClosedAtEdgeMidpoints) {
  // One point: an octahedron with vertices half a pitch from its node.
  PointCloud one(1, 3);
  one << 0.1f, 0.2f, 0.3f;
  auto g1 = BuildOccupancyGrid(one, OccupancyGridOptions());
  ASSERT_TRUE(g1.ok()) << g1.status();
  const TriangleMesh octahedron = MarchingCubes(*g1);
  EXPECT_EQ(octahedron.num_vertices(), 6);
  EXPECT_EQ(octahedron.num_faces(), 8);
  EXPECT_TRUE(IsClosedManifold(octahedron));
  EXPECT_NEAR(ComputeVolume(octahedron), 0.01 * 0.01 * 0.01 / 6, 1e-12);

  // A solid 10 x 10 x 10 block of nodes: one closed surface, less than the
  // block's voxels (corners and edges are cut off), more than its node hull.
  PointCloud block(1000, 3);
  for (int i = 0; i < 1000; ++i)
    block.row(i) << 0.01f * (i % 10), 0.01f * ((i / 10) % 10), 0.01f * (i / 100);
  auto gb = BuildOccupancyGrid(block, OccupancyGridOptions());
  ASSERT_TRUE(gb.ok()) << gb.status();
  const TriangleMesh block_mesh = MarchingCubes(*gb);
  EXPECT_TRUE(IsClosedManifold(block_mesh));
  EXPECT_TRUE(testing::AtGridEdgeMidpoints(block_mesh, gb->origin, gb->pitch));
  EXPECT_EQ(block_mesh.num_vertices() - block_mesh.num_faces() * 3 / 2 + block_mesh.num_faces(), 2);
  const double volume = ComputeVolume(block_mesh);
  EXPECT_GT(volume, 0.09 * 0.09 * 0.09);
  EXPECT_LT(volume, 0.1 * 0.1 * 0.1);

  // Scattered points (diagonal neighbours, ambiguous faces) and a sphere
  // shell: closed, oriented, vertices at edge midpoints.
  Rng rng(9);
  PointCloud cloud(3000, 3);
  for (int i = 0; i < 3000; ++i) {
    if (i < 1000) {
      cloud.row(i) << rng.Uniform(0.0, 0.08), rng.Uniform(0.0, 0.08), rng.Uniform(0.0, 0.08);
    } else {
      const Vec3 d(rng.Normal(), rng.Normal(), rng.Normal());
      cloud.row(i) = (Vec3(0.2, 0.0, 0.0) + 0.06 * d.normalized()).cast<float>().transpose();
    }
  }
  auto g = BuildOccupancyGrid(cloud, OccupancyGridOptions());
  ASSERT_TRUE(g.ok()) << g.status();
  const TriangleMesh mesh = MarchingCubes(*g);
  ASSERT_GT(mesh.num_faces(), 1000);
  EXPECT_TRUE(IsClosedManifold(mesh));
  EXPECT_TRUE(testing::AtGridEdgeMidpoints(mesh, g->origin, g->pitch));
  EXPECT_GT(ComputeVolume(mesh), 0);
}

TEST(MarchingCubesTest, EmptyWhenNothingIsCrossed) {
  EXPECT_TRUE(MarchingCubes(Grid(5, 0.1, Vec3::Zero())).empty());
  EXPECT_TRUE(MarchingCubes(ScalarGrid()).empty());
}

}  // namespace
}  // namespace scn::baselines
