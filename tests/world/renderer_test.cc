#include "core/world/renderer.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <thread>

#include "core/geometry/pose.h"

namespace scn {
namespace {

constexpr double kTol = 1e-3;  // 1 mm

// A square at height z, half-size `half` (two triangles, normal +z).
TriangleMesh Plane(double half, double z = 0.0) {
  TriangleMesh m;
  m.vertices.resize(4, 3);
  m.vertices << -half, -half, z, half, -half, z, half, half, z, -half, half, z;
  m.faces.resize(2, 3);
  m.faces << 0, 1, 2, 0, 2, 3;
  return m;
}

// Axis-aligned box [lo, hi], 12 triangles, counter-clockwise from outside.
TriangleMesh Box(const Vec3& lo, const Vec3& hi) {
  TriangleMesh m;
  m.vertices.resize(8, 3);
  for (int i = 0; i < 8; ++i) {
    m.vertices.row(i) << (i & 1 ? hi.x() : lo.x()), (i & 2 ? hi.y() : lo.y()),
        (i & 4 ? hi.z() : lo.z());
  }
  m.faces.resize(12, 3);
  m.faces << 0, 2, 1, 1, 2, 3,  // z = lo
      4, 5, 6, 5, 7, 6,         // z = hi
      0, 1, 4, 1, 5, 4,         // y = lo
      2, 6, 3, 3, 6, 7,         // y = hi
      0, 4, 2, 2, 4, 6,         // x = lo
      1, 3, 5, 3, 7, 5;         // x = hi
  return m;
}

// UV sphere: `slices` around z, `stacks` from pole to pole.
TriangleMesh Sphere(const Vec3& c, double r, int slices, int stacks) {
  TriangleMesh m;
  const int rings = stacks - 1;
  m.vertices.resize(2 + rings * slices, 3);
  m.vertices.row(0) = (c + Vec3(0, 0, r)).transpose();
  m.vertices.row(1) = (c - Vec3(0, 0, r)).transpose();
  for (int i = 0; i < rings; ++i) {
    const double th = M_PI * (i + 1) / stacks;
    for (int j = 0; j < slices; ++j) {
      const double ph = 2 * M_PI * j / slices;
      m.vertices.row(2 + i * slices + j) =
          (c + r * Vec3(std::sin(th) * std::cos(ph), std::sin(th) * std::sin(ph), std::cos(th)))
              .transpose();
    }
  }
  auto at = [&](int i, int j) { return 2 + i * slices + (j % slices); };
  m.faces.resize(2 * slices + 2 * slices * (rings - 1), 3);
  int f = 0;
  for (int j = 0; j < slices; ++j) {
    m.faces.row(f++) << 0, at(0, j), at(0, j + 1);
    m.faces.row(f++) << 1, at(rings - 1, j + 1), at(rings - 1, j);
  }
  for (int i = 0; i + 1 < rings; ++i) {
    for (int j = 0; j < slices; ++j) {
      m.faces.row(f++) << at(i, j), at(i + 1, j), at(i + 1, j + 1);
      m.faces.row(f++) << at(i, j), at(i + 1, j + 1), at(i, j + 1);
    }
  }
  return m;
}

struct Ray {
  Vec3 o, d;  // d has camera-frame z component 1, so t is the depth
};
Ray PixelRay(const Camera& camera, int u, int v) {
  const CameraIntrinsics& k = camera.intrinsics;
  const Vec3 d_C((u - k.cx) / k.fx, (v - k.cy) / k.fy, 1.0);
  return {camera.X_WC.translation(), camera.X_WC.linear() * d_C};
}

// Depth at which the ray meets the square plane z = h of half-size `half`;
// 0 on a miss.
double PlaneDepth(const Ray& ray, double h, double half) {
  if (ray.d.z() == 0) return 0;
  const double t = (h - ray.o.z()) / ray.d.z();
  if (t <= 0) return 0;
  const Vec3 p = ray.o + t * ray.d;
  return (std::abs(p.x()) <= half && std::abs(p.y()) <= half) ? t : 0;
}

// Entry depth of the ray into box [lo, hi] (slab test); 0 on a miss.
double BoxDepth(const Ray& ray, const Vec3& lo, const Vec3& hi) {
  double t0 = 0, t1 = std::numeric_limits<double>::infinity();
  for (int a = 0; a < 3; ++a) {
    const double inv = 1.0 / ray.d[a];
    double ta = (lo[a] - ray.o[a]) * inv, tb = (hi[a] - ray.o[a]) * inv;
    if (ta > tb) std::swap(ta, tb);
    t0 = std::max(t0, ta);
    t1 = std::min(t1, tb);
  }
  return t0 <= t1 && t0 > 0 ? t0 : 0;
}

Camera TopDown(double height) {
  Camera camera;
  camera.X_WC = LookAt(Vec3(0, 0, height), Vec3::Zero(), Vec3::UnitZ());
  return camera;
}

TEST(RendererTest, TopDownPlaneIsAtConstantDepth) {
  DepthRenderer renderer;
  EXPECT_EQ(renderer.AddMesh(Plane(10.0)), 0);
  const DepthImage image = renderer.Render(TopDown(1.0));
  ASSERT_EQ(image.width, 640);
  ASSERT_EQ(image.height, 480);
  ASSERT_EQ(image.depth.size(), 640u * 480u);
  double max_err = 0;
  for (size_t i = 0; i < image.depth.size(); ++i) {
    max_err = std::max(max_err, std::abs(image.depth[i] - 1.0));
    ASSERT_EQ(image.segment[i], 0) << "pixel " << i;
  }
  EXPECT_LT(max_err, kTol);
}

TEST(RendererTest, TiltedCameraMatchesAnalyticPlaneDepth) {
  DepthRenderer renderer;
  const double half = 10.0;
  renderer.AddMesh(Plane(half));
  std::vector<Camera> cameras = {MakeCamera(0.0, 0.6, 1.5), MakeCamera(0.2, 1.0, 2.0),
                                 MakeCamera(-0.2, 0.8, 1.7, Vec3(0.1, 0.2, 0.0))};
  Rng rng(1);
  for (int i = 0; i < 3; ++i) cameras.push_back(SampleCamera(rng));
  // A near-horizontal camera whose upper rows see past the plane's edge.
  cameras.push_back(MakeCamera(0.0, 0.15, 1.5));
  int misses = 0;
  for (const Camera& camera : cameras) {
    const DepthImage image = renderer.Render(camera, 2);
    double max_err = 0;
    for (int v = 0; v < image.height; ++v) {
      for (int u = 0; u < image.width; ++u) {
        const double expected = PlaneDepth(PixelRay(camera, u, v), 0.0, half);
        const double got = image.at(u, v);
        if (expected == 0) {
          ++misses;
          ASSERT_EQ(got, 0.0f) << u << "," << v;
          ASSERT_EQ(image.segment[size_t(v) * image.width + u], -1);
          continue;
        }
        max_err = std::max(max_err, std::abs(got - expected));
      }
    }
    EXPECT_LT(max_err, kTol);
  }
  EXPECT_GT(misses, 0);  // the last camera does see the horizon
}

TEST(RendererTest, BoxOnPlaneTopDown) {
  DepthRenderer renderer;
  const Vec3 lo(-0.1, -0.1, 0.0), hi(0.1, 0.1, 0.2);
  ASSERT_EQ(renderer.AddMesh(Plane(10.0)), 0);
  ASSERT_EQ(renderer.AddMesh(Box(lo, hi)), 1);
  const Camera camera = TopDown(1.0);
  const DepthImage image = renderer.Render(camera);
  int box_pixels = 0, plane_pixels = 0;
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const Ray ray = PixelRay(camera, u, v);
      const Vec3 p = ray.o + (0.8 / -ray.d.z()) * ray.d;  // on the box top plane
      const double m = std::max(std::abs(p.x()), std::abs(p.y()));
      if (std::abs(m - 0.1) < 1e-4) continue;  // on an edge: either answer is right
      const bool on_box = m < 0.1;
      const int32_t seg = image.segment[size_t(v) * image.width + u];
      if (on_box) {
        ++box_pixels;
        ASSERT_NEAR(image.at(u, v), 0.8, kTol) << u << "," << v;
        ASSERT_EQ(seg, 1);
      } else {
        ++plane_pixels;
        ASSERT_NEAR(image.at(u, v), 1.0, kTol) << u << "," << v;
        ASSERT_EQ(seg, 0);
      }
    }
  }
  // The box top spans about 0.2 / 0.8 * 616 = 154 pixels a side.
  EXPECT_NEAR(box_pixels, 154 * 154, 2 * 154 * 2);
  EXPECT_GT(plane_pixels, 0);

  // Deprojecting only the box gives points on its top face.
  const PointCloud box_W = Deproject(image, camera, 1);
  EXPECT_EQ(box_W.rows(), std::count(image.segment.begin(), image.segment.end(), 1));
  for (int i = 0; i < box_W.rows(); ++i) {
    ASSERT_NEAR(box_W(i, 2), 0.2, kTol);
    ASSERT_LE(std::abs(box_W(i, 0)), 0.1 + kTol);
    ASSERT_LE(std::abs(box_W(i, 1)), 0.1 + kTol);
  }
}

TEST(RendererTest, BoxOnPlaneTiltedMatchesAnalytic) {
  DepthRenderer renderer;
  const Vec3 lo(-0.1, -0.1, 0.0), hi(0.1, 0.1, 0.2);
  renderer.AddMesh(Plane(10.0));
  renderer.AddMesh(Box(lo, hi));
  const Camera camera = MakeCamera(0.15, 0.7, 1.0);
  const DepthImage image = renderer.Render(camera, 2);
  const Vec3 eps = Vec3::Constant(1e-4);
  int box_pixels = 0, checked = 0;
  for (int v = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u) {
      const Ray ray = PixelRay(camera, u, v);
      const double in = BoxDepth(ray, lo + eps, hi - eps);
      const double out = BoxDepth(ray, lo - eps, hi + eps);
      if ((in > 0) != (out > 0)) continue;  // grazes an edge
      const int32_t seg = image.segment[size_t(v) * image.width + u];
      ++checked;
      if (in > 0) {
        ++box_pixels;
        ASSERT_NEAR(image.at(u, v), BoxDepth(ray, lo, hi), kTol) << u << "," << v;
        ASSERT_EQ(seg, 1);
      } else {
        ASSERT_NEAR(image.at(u, v), PlaneDepth(ray, 0.0, 10.0), kTol) << u << "," << v;
        ASSERT_EQ(seg, 0);
      }
    }
  }
  EXPECT_GT(box_pixels, 1000);
  EXPECT_GT(checked, 640 * 480 * 9 / 10);
}

TEST(RendererTest, DeprojectedPlaneLiesOnPlaneAndProjectsBack) {
  DepthRenderer renderer;
  renderer.AddMesh(Plane(10.0));
  const Camera camera = MakeCamera(0.1, 0.75, 1.8);
  const DepthImage image = renderer.Render(camera, 2);
  const PointCloud cloud_W = Deproject(image, camera);
  ASSERT_EQ(cloud_W.rows(), 640 * 480);  // every pixel hits the plane
  EXPECT_LT(cloud_W.col(2).cwiseAbs().maxCoeff(), kTol);
  const auto uvz = Project(cloud_W, camera);
  double max_du = 0, max_dz = 0;
  for (int v = 0, row = 0; v < image.height; ++v) {
    for (int u = 0; u < image.width; ++u, ++row) {
      max_du = std::max({max_du, std::abs(uvz(row, 0) - u), std::abs(uvz(row, 1) - v)});
      max_dz = std::max(max_dz, std::abs(uvz(row, 2) - image.at(u, v)));
    }
  }
  EXPECT_LT(max_du, 1e-2);
  EXPECT_LT(max_dz, 1e-5);
}

TEST(RendererTest, ThreadCountDoesNotChangeTheImage) {
  DepthRenderer renderer;
  renderer.AddMesh(Plane(0.8));
  renderer.AddMesh(Box(Vec3(-0.1, -0.2, 0), Vec3(0.1, 0.0, 0.3)));
  renderer.AddMesh(Sphere(Vec3(0.2, 0.2, 0.1), 0.1, 32, 16));
  const Camera camera = MakeCamera(-0.1, 0.8, 1.6);
  const DepthImage one = renderer.Render(camera, 1);
  const DepthImage two = renderer.Render(camera, 2);
  const DepthImage all = renderer.Render(camera, 0);
  const DepthImage many = renderer.Render(camera, 7);
  EXPECT_EQ(one.depth, two.depth);
  EXPECT_EQ(one.segment, two.segment);
  EXPECT_EQ(one.depth, all.depth);
  EXPECT_EQ(one.depth, many.depth);
  EXPECT_EQ(one.segment, many.segment);
  for (int s = 0; s < 3; ++s) {
    EXPECT_GT(std::count(one.segment.begin(), one.segment.end(), s), 100) << s;
  }

  // Concurrent renders from several threads (the first render has already
  // committed; also covers Render being const and thread-safe).
  DepthImage concurrent[2];
  std::thread a([&] { concurrent[0] = renderer.Render(camera, 1); });
  std::thread b([&] { concurrent[1] = renderer.Render(camera, 2); });
  a.join();
  b.join();
  EXPECT_EQ(concurrent[0].depth, one.depth);
  EXPECT_EQ(concurrent[1].segment, one.segment);
}

TEST(RendererTest, ConcurrentFirstRendersCommitOnce) {
  DepthRenderer renderer;
  renderer.AddMesh(Plane(10.0));
  const Camera camera = TopDown(1.0);
  DepthImage images[4];
  std::vector<std::thread> threads;
  for (auto& image : images) threads.emplace_back([&] { image = renderer.Render(camera); });
  for (auto& t : threads) t.join();
  for (const auto& image : images) EXPECT_EQ(image.depth, images[0].depth);
  EXPECT_NEAR(images[0].at(320, 240), 1.0, kTol);
}

TEST(RendererTest, EmptySceneAndEmptyMeshes) {
  DepthRenderer empty;
  const DepthImage none = empty.Render(TopDown(1.0));
  EXPECT_TRUE(std::all_of(none.depth.begin(), none.depth.end(), [](float z) { return z == 0; }));
  EXPECT_TRUE(
      std::all_of(none.segment.begin(), none.segment.end(), [](int32_t s) { return s == -1; }));

  DepthRenderer renderer;
  EXPECT_EQ(renderer.AddMesh(TriangleMesh()), 0);  // takes an id, never hit
  EXPECT_EQ(renderer.AddMesh(Plane(10.0)), 1);
  EXPECT_EQ(renderer.num_meshes(), 2);
  const DepthImage image = renderer.Render(TopDown(1.0));
  EXPECT_TRUE(
      std::all_of(image.segment.begin(), image.segment.end(), [](int32_t s) { return s == 1; }));

  Camera tiny;
  tiny.intrinsics.width = 5;  // not a multiple of the 4 x 4 tile
  tiny.intrinsics.height = 3;
  tiny.intrinsics.cx = 2;
  tiny.intrinsics.cy = 1;
  tiny.X_WC = TopDown(2.0).X_WC;
  const DepthImage small = renderer.Render(tiny, 2);
  ASSERT_EQ(small.depth.size(), 15u);
  for (float z : small.depth) EXPECT_NEAR(z, 2.0, kTol);

  // RenderInto reuses a caller's image, resizing and clearing it.
  DepthImage reused = renderer.Render(TopDown(1.0));
  renderer.RenderInto(tiny, &reused, 1);
  EXPECT_EQ(reused.width, 5);
  EXPECT_EQ(reused.height, 3);
  EXPECT_EQ(reused.depth, small.depth);
  EXPECT_EQ(reused.segment, small.segment);
}

TEST(RendererDeathTest, AddMeshAfterRenderAborts) {
  GTEST_FLAG_SET(death_test_style, "threadsafe");
  EXPECT_DEATH(
      {
        DepthRenderer renderer;
        renderer.AddMesh(Plane(1.0));
        renderer.Render(TopDown(1.0));
        renderer.AddMesh(Plane(1.0));
      },
      "check failed");
}

TEST(RendererTest, TimingTabletopScene) {
  using Clock = std::chrono::steady_clock;
  const auto c0 = Clock::now();
  DepthRenderer renderer;
  const double construct = std::chrono::duration<double, std::milli>(Clock::now() - c0).count();
  int64_t triangles = 0;
  auto add = [&](const TriangleMesh& m) {
    triangles += m.num_faces();
    renderer.AddMesh(m);
  };
  add(Box(Vec3(-0.5, -0.8, -0.05), Vec3(0.5, 0.8, 0.0)));  // the table
  for (int i = 0; i < 10; ++i) {
    const double x = -0.35 + 0.175 * (i % 5), y = (i < 5 ? -0.3 : 0.3);
    add(Sphere(Vec3(x, y, 0.07), 0.07, 48, 22));
  }
  const Camera camera = MakeCamera(0.05, 0.8, 1.75);
  auto time_ms = [&](int threads, int reps, DepthImage* out) {
    double best = 1e9;
    for (int r = 0; r < reps; ++r) {
      const auto t0 = Clock::now();
      renderer.RenderInto(camera, out, threads);
      best = std::min(best, std::chrono::duration<double, std::milli>(Clock::now() - t0).count());
    }
    return best;
  };
  DepthImage image;
  const double first = time_ms(1, 1, &image);  // includes the BVH build
  const double t1 = time_ms(1, 10, &image);
  const double t2 = time_ms(2, 10, &image);
  const int64_t hits =
      std::count_if(image.depth.begin(), image.depth.end(), [](float z) { return z > 0; });
  std::printf(
      "[ timing ] 640x480 depth render, %lld triangles, %lld hit pixels: "
      "device %.2f ms, first %.2f ms (with commit), 1 thread %.2f ms, 2 threads %.2f ms\n",
      static_cast<long long>(triangles), static_cast<long long>(hits), construct, first, t1, t2);
  EXPECT_GT(hits, 0);
}

}  // namespace
}  // namespace scn
