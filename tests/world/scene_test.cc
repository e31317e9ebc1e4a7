#include "core/world/scene.h"

#include <gtest/gtest.h>

#include "core/world/pair_generator.h"
#include "core/world/queries.h"
#include "core/geometry/pose.h"

namespace scn {
namespace {

std::shared_ptr<ObjectSource> Procedural() {
  auto s = ObjectSource::Create(ObjectSourceOptions());
  EXPECT_TRUE(s.ok()) << s.status();
  return *s;
}

TEST(SceneTest, ObjectsRestOnTableApartAndInsideVolume) {
  auto source = Procedural();
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    Rng rng(seed);
    auto scene = GenerateScene(*source, rng);
    ASSERT_TRUE(scene.ok()) << scene.status();
    EXPECT_GE(scene->objects.size(), 8u);  // drawn 10..20, a crowded table may drop a few
    EXPECT_LE(scene->objects.size(), 20u);
    const SceneVolume vol;
    for (size_t i = 0; i < scene->objects.size(); ++i) {
      const auto& o = scene->objects[i];
      const Aabb b = TransformBounds(o.X_WO, o.model->bounds_O);
      const TriangleMesh m = TransformMesh(o.X_WO, o.model->mesh_O);
      EXPECT_NEAR(m.vertices.col(2).minCoeff(), 0.0, 1e-6) << "object " << i << " not on the table";
      EXPECT_GE(b.min.x(), vol.lower.x() - 1e-9);
      EXPECT_LE(b.max.y(), vol.upper.y() + 1e-9);
      EXPECT_LE(b.max.z(), vol.upper.z() + 1e-9);
      // No two objects touch.
      CollisionScene others;
      for (size_t j = 0; j < scene->objects.size(); ++j)
        if (j != i) others.AddObject(scene->objects[j].collision, scene->objects[j].X_WO);
      EXPECT_FALSE(others.CollidesWithObjects(*o.collision, o.X_WO)) << "object " << i;
    }
  }
}

TEST(QueriesTest, TrajectoriesAreLinearAndInVolume) {
  Rng rng(3);
  const SceneVolume vol;
  QueryOptions q;
  const PoseArray poses = GenerateTrajectoryQueries(vol, q, rng);
  ASSERT_EQ(poses.rows(), 64 * 32);
  for (int64_t i = 0; i < poses.rows(); ++i) {
    EXPECT_TRUE(vol.Contains(poses.block<1, 3>(i, 0).cast<double>().transpose()));
    EXPECT_NEAR((poses.block<1, 4>(i, 3).norm()), 1.0f, 1e-5f);
  }
  // Midpoint of a trajectory's translations is the mean of its ends.
  const Eigen::RowVector3f a = poses.block<1, 3>(0, 0), b = poses.block<1, 3>(31, 0);
  const Eigen::RowVector3f m = poses.block<1, 3>(10, 0);
  const Eigen::RowVector3f expected = a + (b - a) * (10.0f / 31.0f);
  EXPECT_LT((m - expected).norm(), 1e-5f);
}

TEST(PairGeneratorTest, DeterministicAndConsistent) {
  auto source = Procedural();
  PairOptions opt;
  opt.queries.num_trajectories = 8;
  auto gen = std::make_shared<PairGenerator>(source, opt, 42);
  auto a = gen->Generate(3), b = gen->Generate(3);
  ASSERT_TRUE(a.ok()) << a.status();
  ASSERT_TRUE(b.ok());
  EXPECT_EQ(a->sample.labels, b->sample.labels);
  EXPECT_TRUE(a->sample.scene_cloud_M == b->sample.scene_cloud_M);
  EXPECT_EQ(a->sample.scene_cloud_M.rows(), 32768);
  EXPECT_EQ(a->sample.object_cloud_Q.rows(), 1024);
  EXPECT_EQ(a->sample.poses.rows(), 8 * 32);
  // The object cloud is centred on its centroid (sampling moves it a little).
  EXPECT_LT(a->sample.object_cloud_Q.colwise().mean().norm(), 0.01f);
  // The scene cloud lies in the volume.
  const SceneVolume vol;
  for (int64_t i = 0; i < a->sample.scene_cloud_M.rows(); i += 97)
    EXPECT_TRUE(vol.Contains(a->sample.scene_cloud_M.row(i).cast<double>().transpose()));
  // Queries below the table top always collide.
  for (int64_t i = 0; i < a->sample.poses.rows(); ++i)
    if (a->sample.poses(i, 2) < -0.0) {
      // centroid below z = 0 means the object's centroid is inside the table solid
      EXPECT_EQ(a->sample.labels[i], 1) << "query " << i;
    }
}

TEST(StreamingPairSourceTest, StreamEqualsDirectGeneration) {
  auto source = Procedural();
  PairOptions opt;
  opt.queries.num_trajectories = 2;
  auto gen = std::make_shared<PairGenerator>(source, opt, 5);
  StreamingPairSource stream(gen, 2, 10, 4);
  for (uint64_t i = 10; i < 14; ++i) {
    auto s = stream.Next();
    ASSERT_TRUE(s.ok());
    EXPECT_EQ(s->pair_index, i);
    auto d = gen->Generate(i);
    EXPECT_EQ(s->labels, d->sample.labels);
  }
}

}  // namespace
}  // namespace scn
