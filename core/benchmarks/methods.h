// The checkers the paper's benchmarks compare, built once and named as in
// the tables: the learned model (given by the caller), mc-fcl, mc-fcl with
// fully observed object clouds, mc-sdf-scene, mc-sdf-object and the ground
// truth (FCL on the true meshes, the reference).
//
// The paper's reconstructions mesh the clouds as they are (a partial view
// becomes a shell around the seen surfaces), so those rows run the point
// fields with fill_below off. "mc-fcl-fill" is this project's stronger
// table-top variant (everything below a seen surface is solid; see
// core/baselines/point_field.h), reported beside them, not in their place.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/baselines/mesh_checker.h"
#include "core/baselines/sdf_checker.h"
#include "core/benchmarks/trajectory_benchmark.h"

namespace scn::benchmarks {

struct BaselineSetOptions {
  int threads = 0;  // per call; 0 = every core
  // The table the ground truth labels with (the data generator's table).
  double table_size_x = 1.0, table_size_y = 1.6, table_thickness = 0.1;
};

struct BaselineSet {
  std::unique_ptr<baselines::McFclChecker> mc_fcl;       // paper: shells, no fill
  std::unique_ptr<baselines::McFclChecker> mc_fcl_fill;  // table-top fill below surfaces
  std::unique_ptr<baselines::McSdfSceneChecker> mc_sdf_scene;
  std::unique_ptr<baselines::McSdfObjectChecker> mc_sdf_object;
  std::unique_ptr<baselines::GroundTruthChecker> ground_truth;
  std::unique_ptr<MeshEncoder> ground_truth_meshes;  // encodes a pair's true meshes
};

absl::StatusOr<std::unique_ptr<BaselineSet>> MakeBaselineSet(const BaselineSetOptions& options);

// Every method name RunTrajectoryBenchmark rows can take, in table order:
// "learned", "mc-fcl", "mc-fcl-full", "mc-sdf-scene", "mc-sdf-object",
// "mc-fcl-fill", "ground-truth".
std::vector<std::string> TrajectoryMethodNames();

// The methods named in `names` (subset of TrajectoryMethodNames(), any
// order; the table keeps TrajectoryMethodNames() order). `learned` may be
// null when "learned" is not asked for. InvalidArgument for an unknown name.
absl::StatusOr<std::vector<TrajectoryMethod>> MakeTrajectoryMethods(
    const std::vector<std::string>& names, const CollisionChecker* learned,
    const BaselineSet& baselines);

}  // namespace scn::benchmarks
