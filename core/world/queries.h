// Query poses as the method draws them: trajectories between random start
// and end poses in the scene volume, rotations slerped between two random
// rotations.
#pragma once

#include "core/common/random.h"
#include "core/world/pair.h"
#include "core/world/scene.h"

namespace scn {

struct QueryOptions {
  int num_trajectories = 64;
  int poses_per_trajectory = 32;
};

// n = trajectories x poses rows of X_MQ [t, qw qx qy qz], trajectory-major.
PoseArray GenerateTrajectoryQueries(const SceneVolume& volume, const QueryOptions& options,
                                    Rng& rng);

Pose PoseFromRow(const PoseArray& poses, int64_t i);
void SetPoseRow(const Pose& X, int64_t i, PoseArray* poses);

}  // namespace scn
