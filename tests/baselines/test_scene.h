// The hand-made scene every baseline test uses: a 1.0 x 1.6 m table top at
// z = 0 with a 10 cm box at its centre, and a 4 cm cube as the object.
// Clouds are what a camera above would see: the table (not under the box),
// the box's top and sides (never its bottom); the cube cloud covers its
// surface. Deterministic.
#pragma once

#include <gtest/gtest.h>

#include <array>
#include <vector>

#include "core/engine/collision_checker.h"
#include "core/geometry/types.h"

namespace scn::baselines::testing {

struct TestScene {
  PointCloud scene_cloud_M;    // table + box
  TriangleMesh box_mesh_M;     // the true box, [-0.05, 0.05]^2 x [0, 0.1]
  PointCloud object_cloud_O;   // 1,024 points on the cube, centred at O
  TriangleMesh object_mesh_O;  // the true 4 cm cube, centred at O
};

const TestScene& GetTestScene();

// Named poses X_MO and what each must give.
enum class Expect { kCollides, kFree, kOutOfVolume };
struct NamedPose {
  const char* name;
  Pose X_MO;
  Expect expect;
};
std::vector<NamedPose> TestPoses();
// X_MO = a translation by (x, y, z) after a yaw about z after a roll about x.
Pose At(double x, double y, double z, double yaw = 0, double roll = 0);

// Rows of 12 floats for CollisionChecker::ScorePoses.
std::vector<float> PoseRows(const std::vector<NamedPose>& poses);

// `n` poses over the table (random positions in the volume, random yaw,
// tilt up to 30 degrees), seeded; for timing and thread checks.
std::vector<float> RandomPoseRows(int n, uint64_t seed);

// Scores `poses` with `checker` and checks each against its expectation
// (collides: p > 0.5; free: p <= 0.5; out of volume: flagged, p == 0);
// returns the probabilities.
std::vector<float> ExpectPoses(const CollisionChecker& checker, const SceneEncoding& scene,
                               const ObjectEncoding& object, const std::vector<NamedPose>& poses);
// ExpectPoses over TestPoses().
std::vector<float> ExpectTestPoses(const CollisionChecker& checker, const SceneEncoding& scene,
                                   const ObjectEncoding& object);

// NaN and non-orthonormal poses are rejected with InvalidArgument.
void ExpectBadPosesRejected(const CollisionChecker& checker, const SceneEncoding& scene,
                            const ObjectEncoding& object);

// Same answers with 1 and 3 threads on `n` random poses; returns the
// 1-thread probabilities.
std::vector<float> ExpectThreadsAgree(const CollisionChecker& one, const CollisionChecker& three,
                                      const SceneEncoding& scene, const ObjectEncoding& object,
                                      int n);

// Every vertex of `mesh` at the midpoint of an edge of the grid with node 0
// at `origin` and spacing `pitch`: in pitches from the origin, one
// coordinate is a half and the other two are whole.
::testing::AssertionResult AtGridEdgeMidpoints(const TriangleMesh& mesh, const Vec3& origin,
                                               double pitch);

}  // namespace scn::baselines::testing
