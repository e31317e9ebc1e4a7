// The checkers the paper's benchmarks compare, built once and named as in
// the tables: the learned model (given by the caller), mc-fcl, mc-fcl with
// fully observed object clouds, mc-sdf-scene, mc-sdf-object and the ground
// truth (FCL on the true meshes, the reference).
//
// "mc-fcl" / "mc-fcl-full" follow the published reference baseline: binary
// occupancy grids of both clouds at 1 cm, marching cubes, FCL mesh-mesh,
// no containment check (core/baselines/mesh_checker.h).
// "mc-fcl-tuned" / "mc-fcl-tuned-full" are this project's tuned variant:
// point fields (scene 1 cm / 7.5 mm balls, object 5 mm / 4 mm) with
// fill_below off, plus the containment check.
// The paper's reconstructions mesh the clouds as they are (a partial view
// becomes a shell around the seen surfaces), so the field rows run with
// fill_below off. "mc-fcl-fill" is the tuned variant with the table-top fill
// (everything below a seen surface is solid; core/baselines/point_field.h),
// reported beside them, not in their place.
#pragma once

#include <memory>
#include <string>
#include <vector>

#include "absl/status/statusor.h"
#include "core/baselines/mesh_checker.h"
#include "core/benchmarks/trajectory_benchmark.h"

namespace scn::benchmarks {

struct BaselineSetOptions {
  int threads = 0;  // per call; 0 = every core
  // The table the ground truth labels with (the data generator's: the
  // workcell layout's).
  double table_size_x = TableLayout().size_x_m, table_size_y = TableLayout().size_y_m;
  double table_thickness = TableLayout().thickness_m;
};

// The baselines by their catalogue names (core/checkers/catalogue.h), on
// the catalogue's default parameters.
struct BaselineSet {
  std::unique_ptr<CollisionChecker> mc_fcl;        // paper: 1 cm occupancy, no containment
  std::unique_ptr<CollisionChecker> mc_fcl_tuned;  // point fields, no fill, containment
  std::unique_ptr<CollisionChecker> mc_fcl_fill;   // tuned + table-top fill below surfaces
  std::unique_ptr<CollisionChecker> mc_sdf_scene;
  std::unique_ptr<CollisionChecker> mc_sdf_object;
  std::unique_ptr<baselines::GroundTruthChecker> ground_truth;
  std::unique_ptr<MeshEncoder> ground_truth_meshes;  // encodes a pair's true meshes
};

absl::StatusOr<std::unique_ptr<BaselineSet>> MakeBaselineSet(const BaselineSetOptions& options);

// Every method name RunTrajectoryBenchmark rows can take, in table order:
// "learned", "learned-bf16" (the engine's bf16-full precision),
// "learned-fast" (bf16-full and a smaller scene point budget), "mc-fcl",
// "mc-fcl-full", "mc-fcl-tuned", "mc-fcl-tuned-full", "mc-sdf-scene",
// "mc-sdf-object", "mc-fcl-fill", the "-sparse" rows (mc-fcl, mc-fcl-full,
// mc-sdf-scene, mc-sdf-object on SceneInput::kSparseCloud: 4,096 scene
// points, as the published benchmark gave its baselines), "ground-truth".
std::vector<std::string> TrajectoryMethodNames();

// The methods named in `names` (subset of TrajectoryMethodNames(), any
// order; the table keeps TrajectoryMethodNames() order). `learned`,
// `learned_bf16` and `learned_fast` may be null when their rows are not
// asked for.
// InvalidArgument for an unknown name.
absl::StatusOr<std::vector<TrajectoryMethod>> MakeTrajectoryMethods(
    const std::vector<std::string>& names, const CollisionChecker* learned,
    const BaselineSet& baselines, const CollisionChecker* learned_bf16 = nullptr,
    const CollisionChecker* learned_fast = nullptr);

}  // namespace scn::benchmarks
