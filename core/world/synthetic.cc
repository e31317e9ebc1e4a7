#include "core/world/synthetic.h"

#include <cmath>
#include <vector>

#include "core/common/random.h"
#include "core/geometry/pose.h"

namespace scn {
namespace {

struct Box {
  Vec3 lo, hi;
};

// A uniform point on the surface of an axis-aligned box (area-weighted).
Vec3 SampleBoxSurface(const Box& b, Rng& rng) {
  const Vec3 e = b.hi - b.lo;
  const double areas[3] = {e.y() * e.z(), e.x() * e.z(), e.x() * e.y()};
  double u = rng.Uniform(0, 2 * (areas[0] + areas[1] + areas[2]));
  int axis = 0;
  for (; axis < 2 && u >= 2 * areas[axis]; ++axis) u -= 2 * areas[axis];
  Vec3 p(rng.Uniform(b.lo.x(), b.hi.x()), rng.Uniform(b.lo.y(), b.hi.y()),
         rng.Uniform(b.lo.z(), b.hi.z()));
  p[axis] = rng.Bernoulli(0.5) ? b.lo[axis] : b.hi[axis];
  return p;
}

double DistanceToBox(const Vec3& p, const Box& b) {
  const Vec3 d = (b.lo - p).cwiseMax(p - b.hi).cwiseMax(Vec3::Zero());
  return d.norm();
}

}  // namespace

PairSample MakeSyntheticPair(uint64_t seed, const SyntheticPairOptions& o) {
  Rng rng(Rng::Mix(seed, 0x5ce7e));
  PairSample pair;
  pair.seed = seed;
  pair.pair_index = seed;
  std::vector<Box> boxes;
  for (int i = 0; i < o.boxes; ++i) {
    const Vec3 half(rng.Uniform(0.04, 0.12), rng.Uniform(0.04, 0.12), 0);
    const double h = rng.Uniform(0.05, 0.22);
    const Vec3 c(rng.Uniform(-0.35, 0.35), rng.Uniform(-0.6, 0.6), 0);
    boxes.push_back(
        {Vec3(c.x() - half.x(), c.y() - half.y(), 0), Vec3(c.x() + half.x(), c.y() + half.y(), h)});
  }
  pair.num_scene_objects = o.boxes;
  // Scene: 40% table, the rest on the boxes.
  pair.scene_cloud_M.resize(o.scene_points, 3);
  for (int i = 0; i < o.scene_points; ++i) {
    Vec3 p;
    if (boxes.empty() || i % 5 < 2) {
      p = Vec3(rng.Uniform(-0.5, 0.5), rng.Uniform(-0.8, 0.8), 0.0);
    } else {
      p = SampleBoxSurface(boxes[rng.UniformInt(0, boxes.size() - 1)], rng);
    }
    pair.scene_cloud_M.row(i) = p.cast<float>().transpose();
  }
  // Object: a small box, centred.
  const Vec3 oh(rng.Uniform(0.02, 0.05), rng.Uniform(0.02, 0.05), rng.Uniform(0.02, 0.05));
  const Box object{-oh, oh};
  const double radius = oh.norm();
  pair.object_cloud_Q.resize(o.object_points, 3);
  for (int i = 0; i < o.object_points; ++i) {
    pair.object_cloud_Q.row(i) = SampleBoxSurface(object, rng).cast<float>().transpose();
  }
  const Eigen::RowVector3f mean = pair.object_cloud_Q.colwise().mean();
  pair.object_cloud_Q.rowwise() -= mean;
  // Queries, a few just outside the volume.
  pair.poses.resize(o.queries, 7);
  pair.labels.resize(o.queries);
  for (int i = 0; i < o.queries; ++i) {
    const Vec3 t(rng.Uniform(-0.52, 0.52), rng.Uniform(-0.82, 0.82), rng.Uniform(-0.05, 0.32));
    const Eigen::Quaterniond q = RandomQuaternion(rng);
    pair.poses.row(i) << t.x(), t.y(), t.z(), q.w(), q.x(), q.y(), q.z();
    bool hit = t.z() < radius;
    for (const Box& b : boxes) hit = hit || DistanceToBox(t, b) < radius;
    pair.labels[i] = hit ? 1 : 0;
  }
  return pair;
}

}  // namespace scn
