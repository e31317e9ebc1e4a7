#include "core/benchmarks/trajectory_benchmark.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/benchmarks/methods.h"
#include "core/world/pair_generator.h"

namespace scn::benchmarks {
namespace {

// A few freshly generated pairs held in memory, scene meshes kept.
class MemorySource : public PairSource {
 public:
  explicit MemorySource(int pairs) {
    ObjectSourceOptions oo;
    auto objects = ObjectSource::Create(oo);
    EXPECT_TRUE(objects.ok());
    PairOptions po;
    po.scene.min_objects = 4;
    po.scene.max_objects = 6;
    po.queries.num_trajectories = 8;
    po.queries.poses_per_trajectory = 32;
    po.keep_scene_meshes = true;
    PairGenerator gen(*objects, po, /*seed=*/77);
    for (int i = 0; i < pairs; ++i) {
      auto p = gen.Generate(i);
      EXPECT_TRUE(p.ok()) << p.status();
      pairs_.push_back(std::move(p->sample));
    }
  }
  absl::StatusOr<PairSample> Next() override {
    if (next_ >= pairs_.size()) return absl::OutOfRangeError("end");
    return pairs_[next_++];
  }
  absl::Status Rewind() override {
    next_ = 0;
    return absl::OkStatus();
  }
  int64_t size() const override { return static_cast<int64_t>(pairs_.size()); }

 private:
  std::vector<PairSample> pairs_;
  size_t next_ = 0;
};

TEST(TrajectoryBenchmarkTest, GroundTruthReproducesLabelsAndBaselinesRun) {
  auto set = MakeBaselineSet({});
  ASSERT_TRUE(set.ok()) << set.status();
  auto methods =
      MakeTrajectoryMethods({"ground-truth", "mc-sdf-scene", "mc-fcl-full"}, nullptr, **set);
  ASSERT_TRUE(methods.ok()) << methods.status();
  ASSERT_EQ(methods->size(), 3u);
  EXPECT_EQ((*methods)[0].name, "mc-fcl-full");  // table order, not request order
  MemorySource source(2);
  TrajectoryOptions o;
  o.progress = false;
  auto result = RunTrajectoryBenchmark(source, -1, *methods, o);
  ASSERT_TRUE(result.ok()) << result.status();
  EXPECT_EQ(result->pairs, 2);
  EXPECT_EQ(result->queries + result->excluded_queries, 2 * 8 * 32);
  EXPECT_GT(result->queries, 400);
  EXPECT_GT(result->positive_fraction, 0.0);
  const MethodResult& gt = result->methods.back();
  EXPECT_EQ(gt.name, "ground-truth");
  EXPECT_EQ(gt.label_disagreements, 0);
  EXPECT_DOUBLE_EQ(gt.accuracy, 1.0);
  for (const MethodResult& m : result->methods) {
    EXPECT_EQ(m.probabilities.size(), static_cast<size_t>(result->queries));
    EXPECT_GT(m.us_per_query_mean, 0.0) << m.name;
    EXPECT_GT(m.accuracy, 0.5) << m.name;
  }
  const std::string md = TrajectoryMarkdown(*result, "mc-fcl-full");
  EXPECT_NE(md.find("| mc-sdf-scene |"), std::string::npos) << md;
  const auto j = nlohmann::json::parse(TrajectoryJson(*result));
  EXPECT_EQ(j["methods"].size(), 3u);
  EXPECT_EQ(j["methods"][2]["label_disagreements"], 0);
}

TEST(TrajectoryBenchmarkTest, McFclRowsAreTheReferenceAndTheTunedVariant) {
  const std::vector<std::string> names = TrajectoryMethodNames();
  for (const char* n : {"mc-fcl", "mc-fcl-full", "mc-fcl-tuned", "mc-fcl-tuned-full", "mc-fcl-fill",
                        "mc-sdf-scene", "mc-sdf-object", "ground-truth", "learned"})
    EXPECT_NE(std::find(names.begin(), names.end(), n), names.end()) << n;
  auto set = MakeBaselineSet({});
  ASSERT_TRUE(set.ok()) << set.status();
  // The catalogue's checkers, with the options the tables name.
  auto options = [](const std::unique_ptr<CollisionChecker>& c) {
    const auto* mc = dynamic_cast<const baselines::McFclChecker*>(c.get());
    EXPECT_NE(mc, nullptr);
    return mc ? mc->options() : baselines::McFclOptions{};
  };
  // mc-fcl: the published reconstruction (1 cm occupancy, no containment).
  const baselines::McFclOptions ref = options((*set)->mc_fcl);
  EXPECT_EQ(ref.reconstruction, baselines::MeshReconstruction::kOccupancy);
  EXPECT_EQ(ref.scene_occupancy.pitch, 0.01);
  EXPECT_EQ(ref.object_occupancy.pitch, 0.01);
  EXPECT_FALSE(ref.containment);
  // mc-fcl-tuned: point fields, no fill, containment.
  const baselines::McFclOptions tuned = options((*set)->mc_fcl_tuned);
  EXPECT_EQ(tuned.reconstruction, baselines::MeshReconstruction::kPointField);
  EXPECT_FALSE(tuned.scene_field.fill_below);
  EXPECT_FALSE(tuned.object_field.fill_below);
  EXPECT_TRUE(tuned.containment);
  EXPECT_TRUE(options((*set)->mc_fcl_fill).scene_field.fill_below);
  EXPECT_TRUE(options((*set)->mc_fcl_fill).containment);

  auto methods = MakeTrajectoryMethods(
      {"mc-fcl-tuned-full", "mc-fcl-tuned", "mc-fcl-full", "mc-fcl"}, nullptr, **set);
  ASSERT_TRUE(methods.ok()) << methods.status();
  ASSERT_EQ(methods->size(), 4u);
  EXPECT_EQ((*methods)[0].name, "mc-fcl");
  EXPECT_EQ((*methods)[0].checker, (*set)->mc_fcl.get());
  EXPECT_EQ((*methods)[1].checker, (*set)->mc_fcl.get());
  EXPECT_EQ((*methods)[1].object, ObjectInput::kFullCloud);
  EXPECT_EQ((*methods)[2].name, "mc-fcl-tuned");
  EXPECT_EQ((*methods)[2].checker, (*set)->mc_fcl_tuned.get());
  EXPECT_EQ((*methods)[3].checker, (*set)->mc_fcl_tuned.get());
  EXPECT_EQ((*methods)[3].object, ObjectInput::kFullCloud);
}

// "-sparse" rows reconstruct from a draw of sparse_scene_points scene
// points, so the same checker answers differently than on the full cloud;
// "learned-bf16" needs its own checker.
TEST(TrajectoryBenchmarkTest, SparseRowsUseTheSparseSceneCloud) {
  auto set = MakeBaselineSet({});
  ASSERT_TRUE(set.ok()) << set.status();
  auto methods = MakeTrajectoryMethods({"mc-sdf-scene-sparse", "mc-sdf-scene"}, nullptr, **set);
  ASSERT_TRUE(methods.ok()) << methods.status();
  ASSERT_EQ(methods->size(), 2u);
  EXPECT_EQ((*methods)[0].name, "mc-sdf-scene");
  EXPECT_EQ((*methods)[0].scene, SceneInput::kCloud);
  EXPECT_EQ((*methods)[1].scene, SceneInput::kSparseCloud);
  EXPECT_EQ((*methods)[1].checker, (*set)->mc_sdf_scene.get());
  MemorySource source(1);
  TrajectoryOptions o;
  o.progress = false;
  o.sparse_scene_points = 500;
  auto result = RunTrajectoryBenchmark(source, -1, *methods, o);
  ASSERT_TRUE(result.ok()) << result.status();
  const MethodResult& dense = result->methods[0];
  const MethodResult& sparse = result->methods[1];
  EXPECT_NE(dense.probabilities, sparse.probabilities);
  // 500 points leave holes: fewer collisions found.
  EXPECT_LT(sparse.recall, dense.recall);
  EXPECT_EQ(MakeTrajectoryMethods({"learned-bf16"}, nullptr, **set).status().code(),
            absl::StatusCode::kInvalidArgument);
}

TEST(TrajectoryBenchmarkTest, BadMethodsAreRejected) {
  auto set = MakeBaselineSet({});
  ASSERT_TRUE(set.ok());
  EXPECT_EQ(MakeTrajectoryMethods({"bogus"}, nullptr, **set).status().code(),
            absl::StatusCode::kInvalidArgument);
  EXPECT_EQ(MakeTrajectoryMethods({"learned"}, nullptr, **set).status().code(),
            absl::StatusCode::kInvalidArgument);
  MemorySource source(0);
  EXPECT_EQ(RunTrajectoryBenchmark(source, -1, {}).status().code(),
            absl::StatusCode::kInvalidArgument);
}

}  // namespace
}  // namespace scn::benchmarks
