#include "core/planning/robot_query_objects.h"

#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <set>
#include <sstream>

#include "core/world/collision.h"
#include "core/world/dataset.h"
#include "core/world/label_check.h"
#include "core/world/pair_generator.h"
#include "core/world/queries.h"
#include "core/world/scene.h"

namespace scn::planning {
namespace {
namespace fs = std::filesystem;

std::string Slurp(const std::string& p) {
  std::ifstream in(p, std::ios::binary);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

std::shared_ptr<const RobotQueryObjects> BuiltInRobot(double hand_share = 0.3) {
  auto robot = RobotQueryObjects::Create(panda::LinkCollisionModel::BuiltIn(), hand_share);
  EXPECT_TRUE(robot.ok()) << robot.status();
  return *robot;
}

PairOptions SmallOptions() {
  PairOptions opt;
  opt.queries.num_trajectories = 4;
  opt.queries.poses_per_trajectory = 16;
  opt.scene.min_objects = 3;
  opt.scene.max_objects = 5;
  opt.scene_points = 2048;
  opt.object_points = 256;
  opt.keep_scene_meshes = true;
  return opt;
}

std::shared_ptr<PairGenerator> Generator(const PairOptions& opt, uint64_t seed,
                                         ObjectSourceOptions objects = ObjectSourceOptions()) {
  auto source = ObjectSource::Create(objects);
  EXPECT_TRUE(source.ok());
  EXPECT_TRUE(PairGenerator::ValidateOptions(opt).ok());
  return std::make_shared<PairGenerator>(*source, opt, seed);
}

// The ground truth of a pair rebuilt from what it stores: the table and its
// scene meshes (kept with keep_scene_meshes), in the model frame.
CollisionScene StoredScene(const PairSample& s, const PairOptions& opt) {
  CollisionScene scene;
  scene.SetTable(opt.scene.table_size_x, opt.scene.table_size_y);
  for (const TriangleMesh& m : s.scene_meshes_M)
    scene.AddObject(CollisionMesh::Create(m), Pose::Identity());
  return scene;
}

// Distance from p to the nearest face of `mesh`, or a value at most
// `enough` once one face is that near.
double DistanceToMesh(const Vec3& p, const TriangleMesh& mesh, double enough = 0) {
  double d = 1e9;
  for (int64_t f = 0; f < mesh.num_faces() && d > enough; ++f) {
    d = std::min(d, PointTriangleDistance(p, mesh.vertices.row(mesh.faces(f, 0)).transpose(),
                                          mesh.vertices.row(mesh.faces(f, 1)).transpose(),
                                          mesh.vertices.row(mesh.faces(f, 2)).transpose()));
  }
  return d;
}

// The labels a pair carries equal FCL on its stored query mesh against the
// stored scene meshes and the table.
void ExpectLabelsFromMesh(const PairSample& s, const PairOptions& opt) {
  const CollisionScene scene = StoredScene(s, opt);
  const auto query = CollisionMesh::Create(s.object_mesh_Q);
  int64_t collisions = 0;
  for (int64_t i = 0; i < s.poses.rows(); ++i) {
    const uint8_t label = scene.Collides(*query, PoseFromRow(s.poses, i)) ? 1 : 0;
    EXPECT_EQ(label, s.labels[i]) << s.object_name << " query " << i;
    collisions += label;
  }
  EXPECT_GT(collisions, 0) << s.object_name;
}

TEST(RobotQueryObjectsTest, LinkCloudIsTheEngineSampleInTheCentroidFrame) {
  const auto robot = BuiltInRobot(/*hand_share=*/0.0);
  const panda::LinkCollisionModel links = panda::LinkCollisionModel::BuiltIn();
  for (uint64_t seed = 0; seed < 6; ++seed) {
    auto q = robot->Sample(seed, 300);
    ASSERT_TRUE(q.ok()) << q.status();
    EXPECT_EQ(q->category, ShapeCategory::kRobot);
    ASSERT_EQ(q->cloud_Q.rows(), 300);
    EXPECT_LT(q->cloud_Q.cast<double>().colwise().mean().norm(), 1e-5);
    // Find the link by name and undo the centring: every point lies on the
    // link's outer surface, as the engine's link clouds do.
    const panda::LinkShape* shape = nullptr;
    for (int l = 0; l < panda::kNumLinks; ++l) {
      if (q->name == std::string("panda-") + panda::LinkName(static_cast<panda::Link>(l)))
        shape = &links.shape(static_cast<panda::Link>(l));
    }
    ASSERT_NE(shape, nullptr) << q->name;
    ASSERT_EQ(q->mesh_Q.num_vertices(), shape->mesh_L.num_vertices());
    const Vec3 offset_L = (shape->mesh_L.vertices.row(0) - q->mesh_Q.vertices.row(0)).transpose();
    for (int64_t i = 0; i < q->cloud_Q.rows(); ++i) {
      const Vec3 p_L = q->cloud_Q.row(i).transpose().cast<double>() + offset_L;
      const double d = shape->PrimitiveSignedDistance(p_L);
      EXPECT_GT(d, -2e-3) << q->name;
      EXPECT_LT(d, 1e-4) << q->name;
    }
    // Deterministic in the seed.
    auto again = robot->Sample(seed, 300);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(again->name, q->name);
    EXPECT_TRUE(again->cloud_Q == q->cloud_Q);
  }
}

TEST(RobotQueryObjectsTest, GripperAtARandomOpening) {
  const auto robot = BuiltInRobot(/*hand_share=*/1.0);
  auto a = robot->Sample(3, 256);
  auto b = robot->Sample(4, 256);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(a->name.rfind("panda-gripper-", 0), 0u) << a->name;
  EXPECT_NE(a->name, b->name);  // openings differ
  EXPECT_EQ(a->cloud_Q.rows(), 256);
  EXPECT_EQ(RobotQueryObjects::Create(panda::LinkCollisionModel::BuiltIn(), 1.5).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(robot->Sample(1, 0).status().code(), absl::StatusCode::kInvalidArgument);
}

TEST(PairMixTest, RobotPairsAreLabelledOnTheLinkMesh) {
  PairOptions opt = SmallOptions();
  opt.mix.robot_share = 1.0;
  opt.mix.robot_queries = BuiltInRobot(0.5);
  auto gen = Generator(opt, 1001);
  for (uint64_t i = 0; i < 3; ++i) {
    auto g = gen->Generate(i);
    ASSERT_TRUE(g.ok()) << g.status();
    const PairSample& s = g->sample;
    EXPECT_EQ(s.object_category, ShapeCategory::kRobot);
    EXPECT_EQ(s.object_cloud_Q.rows(), opt.object_points);
    EXPECT_EQ(g->object_depth.width, 0);  // sampled, not rendered
    ExpectLabelsFromMesh(s, opt);
  }
}

TEST(PairMixTest, FullCloudsCoverTheWholeObject) {
  // Boxes resting on a face: the face on the table is never seen by the
  // camera, but a cloud over the whole surface has about a sixth of its
  // points there.
  PairOptions opt = SmallOptions();
  opt.mix.full_cloud_share = 1.0;
  ObjectSourceOptions boxes;
  boxes.categories = {ShapeCategory::kBox};
  auto gen = Generator(opt, 1002, boxes);
  auto single_view = Generator(SmallOptions(), 1002, boxes);
  auto bottom_points = [](const PairSample& s) {
    const Aabb box = ComputeBounds(s.object_mesh_Q);
    int64_t n = 0;
    for (int64_t k = 0; k < s.object_cloud_Q.rows(); ++k)
      n += s.object_cloud_Q(k, 2) < box.min.z() + 1e-4 ? 1 : 0;
    return n;
  };
  for (uint64_t i = 0; i < 3; ++i) {
    auto g = gen->Generate(i);
    auto v = single_view->Generate(i);
    ASSERT_TRUE(g.ok() && v.ok()) << g.status();
    const PairSample& s = g->sample;
    EXPECT_EQ(s.object_category, ShapeCategory::kBox);
    ASSERT_EQ(s.object_cloud_Q.rows(), opt.object_points);
    EXPECT_LT(s.object_cloud_Q.cast<double>().colwise().mean().norm(), 1e-5);
    EXPECT_EQ(g->object_depth.width, 0);  // sampled, not rendered
    EXPECT_GT(bottom_points(s), opt.object_points / 20);
    EXPECT_LT(4 * bottom_points(v->sample), bottom_points(s));
    ExpectLabelsFromMesh(s, opt);
  }
}

TEST(PairMixTest, RobotCameraAndNoiseFollowTheirShares) {
  PairOptions opt = SmallOptions();
  opt.mix.robot_camera_share = 1.0;
  opt.mix.noise_share = 1.0;
  auto gen = Generator(opt, 1003);
  PairOptions plain = SmallOptions();
  auto plain_gen = Generator(plain, 1003);
  for (uint64_t i = 0; i < 3; ++i) {
    auto g = gen->Generate(i);
    auto p = plain_gen->Generate(i);
    ASSERT_TRUE(g.ok() && p.ok());
    const Vec3 eye = g->sample.X_MC.translation();
    const auto& r = opt.mix.robot_camera;
    EXPECT_GE(eye.z(), r.pose.distance_min * std::sin(r.pose.elevation_min) - 1e-9);
    EXPECT_LE(eye.norm(), r.pose.distance_max + std::hypot(r.target_jitter_x, r.target_jitter_y));
    EXPECT_FALSE(g->sample.X_MC.isApprox(p->sample.X_MC));
  }
  // Noise drops edge pixels: fewer valid pixels than the clean render of
  // the same scene and camera.
  auto g = gen->Generate(0);
  ASSERT_TRUE(g.ok());
  PairOptions clean = SmallOptions();
  clean.mix.robot_camera_share = 1.0;
  auto clean_gen = Generator(clean, 1003);
  auto c = clean_gen->Generate(0);
  ASSERT_TRUE(c.ok());
  EXPECT_TRUE(g->sample.X_MC.isApprox(c->sample.X_MC));
  auto valid = [](const DepthImage& d) {
    int64_t n = 0;
    for (float z : d.depth) n += z > 0 ? 1 : 0;
    return n;
  };
  EXPECT_LT(valid(g->scene_depth), valid(c->scene_depth));
}

// FNV-1a of the 6 pairs of MixedPairBytesDoNotMoveWhenKindsAreAdded, from
// the code that generated the v2 training data.
constexpr uint64_t kPinnedMixHash = 10860909085520078098ull;

std::shared_ptr<const GripperGraspQueries> BuiltInGrasps() {
  auto g = GripperGraspQueries::Create(panda::LinkCollisionModel::BuiltIn());
  EXPECT_TRUE(g.ok()) << g.status();
  return *g;
}

// Every pair a grasp pair, the gripper from the built-in link model.
PairOptions GraspPairOptions() {
  PairOptions opt = SmallOptions();
  opt.mix.grasp_share = 1.0;
  opt.mix.grasp_queries = BuiltInGrasps();
  return opt;
}

// Grasp pairs: the open gripper, posed at and around grasps of the scene's
// objects (every pose near some object), labelled by FCL on the gripper
// mesh with both outcomes present; table-free scenes keep no point at the
// table; all of it deterministic.
TEST(PairMixTest, GraspPairsPoseTheGripperAtTheScenesObjects) {
  PairOptions opt = GraspPairOptions();
  opt.mix.table_free_share = 0.5;
  auto gen = Generator(opt, 1006);
  int table_free = 0;
  for (uint64_t i = 0; i < 4; ++i) {
    auto g = gen->Generate(i);
    ASSERT_TRUE(g.ok()) << g.status();
    const PairSample& s = g->sample;
    EXPECT_EQ(s.object_name.rfind("panda-gripper-grasp-", 0), 0u) << s.object_name;
    ASSERT_EQ(s.poses.rows(), opt.queries.num_trajectories * opt.queries.poses_per_trajectory);
    ExpectLabelsFromMesh(s, opt);
    int64_t free = 0;
    for (uint8_t l : s.labels) free += l == 0;
    EXPECT_GT(free, 0) << "pair " << i;
    // Every query centroid within 25 cm of an object's centre (a gripper
    // at a grasp, pre-grasp at most 10 cm back, jitter of 1 cm).
    for (int64_t k = 0; k < s.poses.rows(); ++k) {
      const Vec3 t = PoseFromRow(s.poses, k).translation();
      double nearest = 1e9;
      for (const TriangleMesh& m : s.scene_meshes_M)
        nearest = std::min(nearest, (t - m.vertices.colwise().mean().transpose()).norm());
      EXPECT_LT(nearest, 0.25) << "pair " << i << " pose " << k;
    }
    int64_t low = 0;
    for (int64_t k = 0; k < s.scene_cloud_M.rows(); ++k) low += s.scene_cloud_M(k, 2) < 0.003f;
    table_free += low == 0;
    auto again = gen->Generate(i);
    ASSERT_TRUE(again.ok());
    EXPECT_EQ(EncodePair(again->sample), EncodePair(s));
  }
  EXPECT_GT(table_free, 0);
  EXPECT_LT(table_free, 4);
  PairOptions bad = SmallOptions();
  bad.mix.grasp_share = 0.5;  // no sampler
  EXPECT_EQ(PairGenerator::ValidateOptions(bad).code(), absl::StatusCode::kInvalidArgument);
}

// Target-free grasp pairs (the planner's question): every pose grasps one
// object, which leaves the scene cloud (no point on its surface above the
// table) and the
// labels (FCL against the table and the other objects), and its contacts
// are what the labels lose.
TEST(PairMixTest, TargetFreeGraspPairsLeaveTheGraspedObjectOut) {
  PairOptions opt = GraspPairOptions();
  opt.mix.target_free_share = 1.0;
  auto gen = Generator(opt, 1008);
  int target_contacts = 0;
  for (uint64_t i = 0; i < 3; ++i) {
    auto g = gen->Generate(i);
    ASSERT_TRUE(g.ok()) << g.status();
    const PairSample& s = g->sample;
    const size_t at = s.object_name.find("-without-");
    ASSERT_NE(at, std::string::npos) << s.object_name;
    const int j = std::stoi(s.object_name.substr(at + 9));
    ASSERT_GE(j, 0);
    ASSERT_LT(j, static_cast<int>(s.scene_meshes_M.size()));
    const TriangleMesh& target = s.scene_meshes_M[j];
    for (int64_t k = 0; k < s.scene_cloud_M.rows(); ++k) {
      const Vec3 p = s.scene_cloud_M.row(k).transpose().cast<double>();
      if (p.z() < 0.003) continue;  // the table around the object's footprint
      const double d = DistanceToMesh(p, target, 1e-3);
      EXPECT_GT(d, 1e-3) << "pair " << i << ": scene point " << k << " on the grasped object";
    }
    const CollisionScene all = StoredScene(s, opt);
    const auto query = CollisionMesh::Create(s.object_mesh_Q);
    for (int64_t k = 0; k < s.poses.rows(); ++k) {
      const Pose X = PoseFromRow(s.poses, k);
      EXPECT_EQ(s.labels[k], all.Collides(*query, X, j) ? 1 : 0) << "pair " << i << " pose " << k;
      target_contacts += all.Collides(*query, X) && !all.Collides(*query, X, j);
    }
  }
  EXPECT_GT(target_contacts, 0);
  PairOptions bad = opt;
  bad.mix.target_free_share = 1.5;
  EXPECT_EQ(PairGenerator::ValidateOptions(bad).code(), absl::StatusCode::kInvalidArgument);
}

// Part queries (the planner's arm check at a grasp): the hand link or a
// finger alone, with the engine's link cloud, at the very poses the whole
// gripper gets from the same seed (one fixed offset between the two), and
// their pairs labelled by FCL on the part's own mesh.
TEST(PairMixTest, GripperPartsAloneSitWhereTheGripperWould) {
  GripperGraspQueryOptions parts;
  parts.part_share = 1.0;
  auto part_sampler = GripperGraspQueries::Create(panda::LinkCollisionModel::BuiltIn(), parts);
  ASSERT_TRUE(part_sampler.ok()) << part_sampler.status();
  auto whole_sampler = BuiltInGrasps();
  auto source = ObjectSource::Create({});
  ASSERT_TRUE(source.ok());
  Rng rng(1009);
  SceneOptions so;
  so.min_objects = 3;
  so.max_objects = 4;
  auto scene = GenerateScene(**source, rng, so);
  ASSERT_TRUE(scene.ok()) << scene.status();
  std::set<std::string> kinds;
  for (uint64_t seed = 1; seed <= 12; ++seed) {
    auto part = (*part_sampler)->Sample(*scene, seed, 256, 24, -1);
    auto whole = whole_sampler->Sample(*scene, seed, 256, 24, -1);
    ASSERT_TRUE(part.ok() && whole.ok());
    ASSERT_EQ(part->poses_MQ.rows(), whole->poses_MQ.rows());
    if (part->poses_MQ.rows() == 0) continue;
    const std::string& name = part->object.name;
    kinds.insert(name.substr(0, name.find("-grasp-")));
    EXPECT_NE(name.find("-grasp-"), std::string::npos) << name;
    EXPECT_NEAR(part->object.cloud_Q.colwise().mean().norm(), 0, 1e-4) << name;
    const Pose offset = PoseFromRow(whole->poses_MQ, 0).inverse() * PoseFromRow(part->poses_MQ, 0);
    // The part's points, carried into the whole gripper's frame, lie on the
    // whole gripper's surface (within the triangulation of its primitives).
    const TriangleMesh& gripper = whole->object.mesh_Q;
    for (int64_t k = 0; k < part->object.cloud_Q.rows(); k += 16) {
      const Vec3 p = offset * part->object.cloud_Q.row(k).transpose().cast<double>();
      const double d = DistanceToMesh(p, gripper);
      EXPECT_LT(d, 2e-3) << name << " point " << k;
    }
    // The left finger on hand +y, the right on -y, some 4 cm out (the
    // whole gripper is symmetric in y: its sampled centroid lies within
    // about a centimetre of the hand's y = 0 plane).
    const double y = offset.translation().y();
    if (name.rfind("panda-leftfinger", 0) == 0) EXPECT_GT(y, 0.02) << name;
    if (name.rfind("panda-rightfinger", 0) == 0) EXPECT_LT(y, -0.02) << name;
    if (name.rfind("panda-hand", 0) == 0) EXPECT_LT(std::abs(y), 0.015) << name;
    for (int64_t i = 1; i < part->poses_MQ.rows(); ++i) {
      const Pose d = PoseFromRow(whole->poses_MQ, i).inverse() * PoseFromRow(part->poses_MQ, i);
      EXPECT_LT((d.translation() - offset.translation()).norm(), 1e-5) << name << " pose " << i;
      EXPECT_LT((d.linear() - offset.linear()).norm(), 1e-5) << name << " pose " << i;
    }
  }
  EXPECT_TRUE(kinds.count("panda-hand") && kinds.count("panda-leftfinger") &&
              kinds.count("panda-rightfinger"))
      << kinds.size() << " kinds";
  PairOptions opt = GraspPairOptions();
  opt.mix.grasp_queries = *part_sampler;
  auto gen = Generator(opt, 1010);
  for (uint64_t i = 0; i < 2; ++i) {
    auto g = gen->Generate(i);
    ASSERT_TRUE(g.ok()) << g.status();
    ExpectLabelsFromMesh(g->sample, opt);
  }
  parts.part_share = 1.5;
  EXPECT_EQ(
      GripperGraspQueries::Create(panda::LinkCollisionModel::BuiltIn(), parts).status().code(),
      absl::StatusCode::kInvalidArgument);
}

// Clearance labels: the same grasp and robot pairs (same poses, clouds),
// each contact label kept and some free poses now colliding, every label
// FCL's margin test on the stored meshes; the method's pairs keep contact
// labels.
TEST(PairMixTest, LabelClearanceOnlyAddsCollisionsToRobotAndGraspPairs) {
  PairOptions exact = GraspPairOptions();
  exact.mix.robot_share = 0.5;
  exact.mix.robot_queries = BuiltInRobot();
  PairOptions margin = exact;
  margin.mix.label_clearance = 0.005;
  auto a = Generator(exact, 1011), b = Generator(margin, 1011);
  int64_t added = 0;
  for (uint64_t i = 0; i < 3; ++i) {
    auto ga = a->Generate(i), gb = b->Generate(i);
    ASSERT_TRUE(ga.ok() && gb.ok());
    const PairSample &sa = ga->sample, &sb = gb->sample;
    ASSERT_EQ(sa.object_name, sb.object_name);
    ASSERT_TRUE(sa.poses.isApprox(sb.poses));
    const CollisionScene scene = StoredScene(sb, exact);
    const auto query = CollisionMesh::Create(sb.object_mesh_Q);
    for (int64_t k = 0; k < sb.poses.rows(); ++k) {
      EXPECT_GE(sb.labels[k], sa.labels[k]) << sb.object_name << " pose " << k;
      added += sb.labels[k] > sa.labels[k];
      if (k % 8 == 0)
        EXPECT_EQ(sb.labels[k], scene.WithinClearance(*query, PoseFromRow(sb.poses, k), 0.005))
            << sb.object_name << " pose " << k;
    }
  }
  EXPECT_GT(added, 0);
  PairOptions method = SmallOptions();
  method.mix.label_clearance = 0.005;
  method.mix.full_cloud_share = 1.0;  // a mix, but no robot or grasp pair
  auto c = Generator(method, 1012)->Generate(0);
  PairOptions method_exact = method;
  method_exact.mix.label_clearance = 0;
  auto d = Generator(method_exact, 1012)->Generate(0);
  ASSERT_TRUE(c.ok() && d.ok());
  EXPECT_EQ(EncodePair(c->sample), EncodePair(d->sample));
  PairOptions bad = exact;
  bad.mix.label_clearance = 0.06;
  EXPECT_EQ(PairGenerator::ValidateOptions(bad).code(), absl::StatusCode::kInvalidArgument);
}

// Table-free grasp pairs labelled without the table (the planner tests it
// as a plane): the same pairs, poses and clouds; labels differ only where
// the table decided them, and only on table-free pairs.
TEST(PairMixTest, TableFreeLabelsWithoutTheTableDropOnlyTableContacts) {
  PairOptions with = GraspPairOptions();
  with.mix.table_free_share = 0.5;
  PairOptions without = with;
  without.mix.table_free_labels_without_table = true;
  auto a = Generator(with, 1006), b = Generator(without, 1006);
  int64_t dropped = 0;
  int table_free = 0, kept_table = 0;
  for (uint64_t i = 0; i < 6; ++i) {
    auto ga = a->Generate(i), gb = b->Generate(i);
    ASSERT_TRUE(ga.ok() && gb.ok());
    const PairSample &sa = ga->sample, &sb = gb->sample;
    ASSERT_EQ(sa.object_name, sb.object_name);
    ASSERT_TRUE(sa.poses.isApprox(sb.poses));
    ASSERT_TRUE(sa.scene_cloud_M.isApprox(sb.scene_cloud_M));
    int64_t low = 0;
    for (int64_t k = 0; k < sb.scene_cloud_M.rows(); ++k) low += sb.scene_cloud_M(k, 2) < 0.003f;
    if (low > 0) {  // the table is in the cloud: the labels keep it
      ++kept_table;
      EXPECT_EQ(EncodePair(sa), EncodePair(sb)) << "pair " << i;
      continue;
    }
    ++table_free;
    const CollisionScene scene = StoredScene(sb, with);
    const auto query = CollisionMesh::Create(sb.object_mesh_Q);
    for (int64_t k = 0; k < sb.poses.rows(); ++k) {
      EXPECT_LE(sb.labels[k], sa.labels[k]) << "pair " << i << " pose " << k;
      dropped += sb.labels[k] < sa.labels[k];
      if (sb.labels[k] < sa.labels[k]) {
        const Pose X = PoseFromRow(sb.poses, k);
        EXPECT_FALSE(scene.CollidesWithObjects(*query, X)) << "pair " << i << " pose " << k;
      }
    }
  }
  EXPECT_GT(table_free, 0);
  EXPECT_GT(kept_table, 0);
  EXPECT_GT(dropped, 0);
}

// A mixed pair's bytes are pinned: new kinds of pair draw from streams of
// their own, so datasets made before them (v2) regenerate byte for byte.
// If this fails, a change moved an existing kind's random draws.
TEST(PairMixTest, MixedPairBytesDoNotMoveWhenKindsAreAdded) {
  PairOptions opt = SmallOptions();
  opt.mix.robot_share = 0.25;
  opt.mix.full_cloud_share = 0.25;
  opt.mix.noise_share = 0.3;
  opt.mix.robot_camera_share = 0.3;
  opt.mix.robot_queries = BuiltInRobot();
  auto gen = Generator(opt, 1007);
  uint64_t h = 1469598103934665603ull;  // FNV-1a over pairs 0..5
  for (uint64_t i = 0; i < 6; ++i) {
    auto g = gen->Generate(i);
    ASSERT_TRUE(g.ok()) << g.status();
    for (unsigned char c : EncodePair(g->sample)) h = (h ^ c) * 1099511628211ull;
  }
  EXPECT_EQ(h, kPinnedMixHash) << "got " << h;
}

TEST(PairMixTest, ZeroSharesAreTheMethodsPairsAndBadSharesAreRefused) {
  PairOptions with_sampler = SmallOptions();
  with_sampler.mix.robot_queries = BuiltInRobot();
  auto a = Generator(SmallOptions(), 1004)->Generate(2);
  auto b = Generator(with_sampler, 1004)->Generate(2);
  ASSERT_TRUE(a.ok() && b.ok());
  EXPECT_EQ(EncodePair(a->sample), EncodePair(b->sample));
  PairOptions bad = SmallOptions();
  bad.mix.robot_share = 0.5;  // no sampler
  EXPECT_EQ(PairGenerator::ValidateOptions(bad).code(), absl::StatusCode::kInvalidArgument);
  bad.mix.robot_share = 1.5;
  bad.mix.robot_queries = BuiltInRobot();
  EXPECT_EQ(PairGenerator::ValidateOptions(bad).code(), absl::StatusCode::kInvalidArgument);
}

TEST(PairMixTest, MixedDatasetIsByteIdenticalWhateverTheThreads) {
  PairOptions opt = SmallOptions();
  opt.keep_scene_meshes = false;
  opt.mix.robot_share = 0.3;
  opt.mix.full_cloud_share = 0.3;
  opt.mix.noise_share = 0.3;
  opt.mix.robot_camera_share = 0.3;
  opt.mix.robot_queries = BuiltInRobot();
  auto gen = Generator(opt, 1005);
  const fs::path root = fs::path(::testing::TempDir()) / "scn_pair_mix_test";
  fs::remove_all(root);
  GenerateOptions o;
  o.num_pairs = 8;
  o.pairs_per_shard = 4;
  o.progress = false;
  o.seed = 1005;
  o.out_dir = (root / "a").string();
  o.threads = 1;
  ASSERT_TRUE(GenerateDataset(*gen, o, "{}").ok());
  o.out_dir = (root / "b").string();
  o.threads = 2;
  ASSERT_TRUE(GenerateDataset(*gen, o, "{}").ok());
  for (const char* f : {"shard-00000.scnd", "shard-00001.scnd"}) {
    const std::string x = Slurp((root / "a" / f).string()), y = Slurp((root / "b" / f).string());
    ASSERT_FALSE(x.empty()) << f;
    EXPECT_EQ(x, y) << f;
  }
  // Robot pairs read back with their category.
  auto src = OpenDataset((root / "a").string());
  ASSERT_TRUE(src.ok());
  int robot = 0;
  for (int i = 0; i < 8; ++i) {
    auto p = (*src)->Next();
    ASSERT_TRUE(p.ok()) << p.status();
    robot += p->object_category == ShapeCategory::kRobot ? 1 : 0;
  }
  EXPECT_GT(robot, 0);
  EXPECT_LT(robot, 8);
  fs::remove_all(root);
}

}  // namespace
}  // namespace scn::planning
