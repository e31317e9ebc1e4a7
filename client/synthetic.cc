#include "client/synthetic.h"

#include "core/common/random.h"
#include "core/geometry/pose_rows.h"
#include "core/geometry/pose.h"

namespace scn::client {
namespace {

// A point uniformly on the surface of an axis-aligned box (area-weighted
// face choice), box centred at `c` with full sizes `s`.
Vec3 BoxSurfacePoint(Rng& rng, const Vec3& c, const Vec3& s) {
  const double a[3] = {s.y() * s.z(), s.x() * s.z(), s.x() * s.y()};
  const double total = 2 * (a[0] + a[1] + a[2]);
  double u = rng.Uniform() * total;
  int axis = 0;
  for (; axis < 2; ++axis) {
    if (u < 2 * a[axis]) break;
    u -= 2 * a[axis];
  }
  Vec3 p(rng.Uniform(-0.5, 0.5) * s.x(), rng.Uniform(-0.5, 0.5) * s.y(),
         rng.Uniform(-0.5, 0.5) * s.z());
  p[axis] = (rng.Uniform() < 0.5 ? -0.5 : 0.5) * s[axis];
  return c + p;
}

}  // namespace

PointCloud SyntheticTableScene(int64_t n, uint64_t seed) {
  Rng rng(seed);
  PointCloud cloud(n, 3);
  struct Box {
    Vec3 c, s;
  };
  std::vector<Box> boxes;
  for (int i = 0; i < 6; ++i) {
    const Vec3 s(rng.Uniform(0.05, 0.15), rng.Uniform(0.05, 0.15), rng.Uniform(0.05, 0.2));
    const Vec3 c(rng.Uniform(-0.4, 0.4), rng.Uniform(-0.7, 0.7), 0.5 * s.z());
    boxes.push_back({c, s});
  }
  const int64_t table = (n * 6) / 10;
  for (int64_t i = 0; i < n; ++i) {
    Vec3 p;
    if (i < table) {
      p = Vec3(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.8, 0.8), 0.0);
    } else {
      const Box& b = boxes[i % boxes.size()];
      p = BoxSurfacePoint(rng, b.c, b.s);
    }
    cloud.row(i) = p.cast<float>().transpose();
  }
  return cloud;
}

PointCloud SyntheticBoxObject(int64_t n, const Vec3& size, uint64_t seed) {
  Rng rng(seed);
  PointCloud cloud(n, 3);
  for (int64_t i = 0; i < n; ++i)
    cloud.row(i) = BoxSurfacePoint(rng, Vec3::Zero(), size).cast<float>().transpose();
  return cloud;
}

std::vector<float> RandomPoses(int64_t n, uint64_t seed, double z_min, double z_max) {
  Rng rng(seed);
  std::vector<float> poses(12 * n);
  for (int64_t i = 0; i < n; ++i) {
    const Pose X = MakePose(
        RandomRotation(rng),
        Vec3(rng.Uniform(-0.45, 0.45), rng.Uniform(-0.75, 0.75), rng.Uniform(z_min, z_max)));
    PoseToRow12(X, poses.data() + 12 * i);
  }
  return poses;
}

}  // namespace scn::client
