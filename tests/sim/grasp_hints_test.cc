// SIMULATION ONLY: SimControl.SimGraspHints, the given-grasps protocol's
// grasps, from the driver's server on loopback through the client: every
// grasp's contacts lie on the object's true mesh (the scene made again from
// its SceneSpec) at the pose the driver reports; bad requests are refused.
#include <gtest/gtest.h>

#include <algorithm>
#include <limits>

#include "client/sim_control_client.h"
#include "core/sim/workcell.h"
#include "sim_driver/driver.h"

namespace scn::sim_driver {
namespace {

// The distance from p to triangle abc (Ericson, Real-Time Collision
// Detection, 5.1.5: the closest point by Voronoi region).
double PointTriangleDistance(const Vec3& p, const Vec3& a, const Vec3& b, const Vec3& c) {
  const Vec3 ab = b - a, ac = c - a, ap = p - a;
  const double d1 = ab.dot(ap), d2 = ac.dot(ap);
  if (d1 <= 0 && d2 <= 0) return (p - a).norm();
  const Vec3 bp = p - b;
  const double d3 = ab.dot(bp), d4 = ac.dot(bp);
  if (d3 >= 0 && d4 <= d3) return (p - b).norm();
  const double vc = d1 * d4 - d3 * d2;
  if (vc <= 0 && d1 >= 0 && d3 <= 0) return (p - (a + d1 / (d1 - d3) * ab)).norm();
  const Vec3 cp = p - c;
  const double d5 = ab.dot(cp), d6 = ac.dot(cp);
  if (d6 >= 0 && d5 <= d6) return (p - c).norm();
  const double vb = d5 * d2 - d1 * d6;
  if (vb <= 0 && d2 >= 0 && d6 <= 0) return (p - (a + d2 / (d2 - d6) * ac)).norm();
  const double va = d3 * d6 - d5 * d4;
  if (va <= 0 && d4 - d3 >= 0 && d5 - d6 >= 0)
    return (p - (b + (d4 - d3) / ((d4 - d3) + (d5 - d6)) * (c - b))).norm();
  const double denom = 1 / (va + vb + vc);
  return (p - (a + ab * (vb * denom) + ac * (vc * denom))).norm();
}

double DistanceToMesh(const TriangleMesh& mesh, const Vec3& p) {
  double best = std::numeric_limits<double>::infinity();
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    best = std::min(best, PointTriangleDistance(p, mesh.vertices.row(mesh.faces(f, 0)).transpose(),
                                                mesh.vertices.row(mesh.faces(f, 1)).transpose(),
                                                mesh.vertices.row(mesh.faces(f, 2)).transpose()));
  }
  return best;
}

class GraspHintsTest : public ::testing::Test {
 protected:
  void SetUp() override {
    DriverConfig config;
    config.listen = "127.0.0.1:0";
    config.real_time_factor = 0;
    config.initial_objects = 3;
    auto server = SimDriverServer::Start(config);
    ASSERT_TRUE(server.ok()) << server.status();
    server_ = *std::move(server);
    client::SimControlClientOptions options;
    options.target = "127.0.0.1:" + std::to_string(server_->port());
    auto control = client::SimControlClient::Connect(options);
    ASSERT_TRUE(control.ok()) << control.status();
    control_ = *std::move(control);
  }

  std::unique_ptr<SimDriverServer> server_;
  std::unique_ptr<client::SimControlClient> control_;
};

TEST_F(GraspHintsTest, GraspsLieOnTheTrueMeshAtTheServedPose) {
  client::SimSceneRequest scene;
  scene.seed = 9302;
  scene.num_objects = 3;
  auto placed = control_->SimReset(scene);
  ASSERT_TRUE(placed.ok()) << placed.status();
  ASSERT_EQ(*placed, 3);
  auto truth = control_->SimGetGroundTruth();
  ASSERT_TRUE(truth.ok()) << truth.status();
  // The true meshes: the scene the driver's Reset generated, made again.
  sim::SceneSpec spec;
  spec.seed = scene.seed;
  spec.num_objects = scene.num_objects;
  spec.max_footprint_width = 0.075;  // the driver's default
  auto remade = sim::Workcell::GenerateEpisodeScene(spec);
  ASSERT_TRUE(remade.ok()) << remade.status();
  ASSERT_EQ(remade->objects.size(), 3u);

  client::SimGraspHintsRequest request;
  request.object_ids = {2, 0};
  request.grasps_per_object = 20;
  request.seed = 5;
  auto hints = control_->SimGraspHints(request);
  ASSERT_TRUE(hints.ok()) << hints.status();
  ASSERT_EQ(hints->size(), 2u);
  EXPECT_EQ((*hints)[0].object_id, 2);
  EXPECT_EQ((*hints)[1].object_id, 0);
  int total = 0;
  for (const client::SimObjectGrasps& object : *hints) {
    const Pose& X_WO = truth->objects[object.object_id].X_WO;
    const TriangleMesh& mesh_O = remade->objects[object.object_id].model->mesh_O;
    EXPECT_LE(object.grasps.size(), 20u);
    for (const client::SimGrasp& g : object.grasps) {
      EXPECT_LT(DistanceToMesh(mesh_O, X_WO.inverse() * g.contact1_W), 1e-5);
      EXPECT_LT(DistanceToMesh(mesh_O, X_WO.inverse() * g.contact2_W), 1e-5);
      EXPECT_NEAR(g.width, (g.contact2_W - g.contact1_W).norm(), 1e-9);
      EXPECT_LT(g.width, panda::kMaxOpening);
      ++total;
    }
  }
  EXPECT_GT(total, 0);
  // The same request, the same grasps.
  auto again = control_->SimGraspHints(request);
  ASSERT_TRUE(again.ok());
  ASSERT_EQ((*again)[0].grasps.size(), (*hints)[0].grasps.size());
  if (!(*hints)[0].grasps.empty()) {
    EXPECT_TRUE((*again)[0].grasps[0].X_WH.isApprox((*hints)[0].grasps[0].X_WH));
  }
}

TEST_F(GraspHintsTest, BadRequestsAreRefused) {
  client::SimGraspHintsRequest none;
  EXPECT_EQ(control_->SimGraspHints(none).status().code(), absl::StatusCode::kInvalidArgument);
  client::SimGraspHintsRequest unknown;
  unknown.object_ids = {0, 99};
  EXPECT_EQ(control_->SimGraspHints(unknown).status().code(), absl::StatusCode::kNotFound);
  client::SimGraspHintsRequest too_many;
  too_many.object_ids = {0};
  too_many.grasps_per_object = 5000;
  EXPECT_EQ(control_->SimGraspHints(too_many).status().code(), absl::StatusCode::kInvalidArgument);
  client::SimGraspHintsRequest wide;
  wide.object_ids = {0};
  wide.opening = 0.2;
  EXPECT_EQ(control_->SimGraspHints(wide).status().code(), absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::sim_driver
