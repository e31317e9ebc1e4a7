#include "core/benchmarks/methods.h"

#include <algorithm>

#include "absl/strings/str_cat.h"
#include "absl/strings/match.h"
#include "absl/strings/str_join.h"
#include "core/checkers/catalogue.h"
#include "core/common/status.h"

namespace scn::benchmarks {
namespace {

class GroundTruthMeshes final : public MeshEncoder {
 public:
  GroundTruthMeshes(const baselines::GroundTruthChecker* checker, const BaselineSetOptions& o)
      : checker_(checker), options_(o) {}
  absl::StatusOr<std::shared_ptr<const SceneEncoding>> EncodeScene(
      const PairSample& pair) const override {
    return checker_->EncodeSceneMeshes(pair.scene_meshes_M, options_.table_size_x,
                                       options_.table_size_y, options_.table_thickness);
  }
  // Dataset meshes are in the centroid frame Q, centred on the cloud mean.
  absl::StatusOr<std::shared_ptr<const ObjectEncoding>> EncodeObject(
      const PairSample& pair) const override {
    return checker_->EncodeObjectMesh(pair.object_mesh_Q, Vec3::Zero());
  }

 private:
  const baselines::GroundTruthChecker* checker_;
  BaselineSetOptions options_;
};

}  // namespace

absl::StatusOr<std::unique_ptr<BaselineSet>> MakeBaselineSet(const BaselineSetOptions& options) {
  const checkers::CheckerCatalogue& catalogue = checkers::BuiltinCheckers();
  checkers::CheckerEnvironment env;
  env.threads = options.threads;
  auto make = [&](const char* name) -> absl::StatusOr<std::unique_ptr<CollisionChecker>> {
    SCN_ASSIGN_OR_RETURN(checkers::CreatedChecker created, catalogue.Create(name, {}, env));
    return std::move(created.checker);
  };
  auto set = std::make_unique<BaselineSet>();
  SCN_ASSIGN_OR_RETURN(set->mc_fcl_fill, make("mc-fcl-fill"));
  SCN_ASSIGN_OR_RETURN(set->mc_fcl_tuned, make("mc-fcl-tuned"));
  SCN_ASSIGN_OR_RETURN(set->mc_fcl, make("mc-fcl"));
  SCN_ASSIGN_OR_RETURN(set->mc_sdf_scene, make("mc-sdf-scene"));
  SCN_ASSIGN_OR_RETURN(set->mc_sdf_object, make("mc-sdf-object"));
  SCN_ASSIGN_OR_RETURN(std::unique_ptr<CollisionChecker> gt, make("ground-truth"));
  // The ground truth also encodes meshes, which only its own type offers.
  set->ground_truth.reset(dynamic_cast<baselines::GroundTruthChecker*>(gt.release()));
  SCN_CHECK(set->ground_truth != nullptr);
  set->ground_truth_meshes = std::make_unique<GroundTruthMeshes>(set->ground_truth.get(), options);
  return set;
}

std::vector<std::string> TrajectoryMethodNames() {
  return {"learned",          "learned-bf16",        "learned-fast",         "mc-fcl",
          "mc-fcl-full",      "mc-fcl-tuned",        "mc-fcl-tuned-full",
          "mc-sdf-scene",     "mc-sdf-object",       "mc-fcl-fill",
          "mc-fcl-sparse",    "mc-fcl-full-sparse",  "mc-sdf-scene-sparse",
          "mc-sdf-object-sparse", "ground-truth"};
}

absl::StatusOr<std::vector<TrajectoryMethod>> MakeTrajectoryMethods(
    const std::vector<std::string>& names, const CollisionChecker* learned,
    const BaselineSet& baselines, const CollisionChecker* learned_bf16,
    const CollisionChecker* learned_fast) {
  const std::vector<std::string> all = TrajectoryMethodNames();
  for (const std::string& n : names)
    if (std::find(all.begin(), all.end(), n) == all.end())
      return absl::InvalidArgumentError(
          absl::StrCat("unknown method '", n, "'; known: ", absl::StrJoin(all, ", ")));
  std::vector<TrajectoryMethod> methods;
  for (const std::string& n : all) {
    if (std::find(names.begin(), names.end(), n) == names.end()) continue;
    TrajectoryMethod m;
    m.name = n;
    // "-sparse": the reference benchmark's baseline input (4,096 scene points).
    std::string base = n;
    if (absl::EndsWith(n, "-sparse")) {
      base = n.substr(0, n.size() - std::string("-sparse").size());
      m.scene = SceneInput::kSparseCloud;
    }
    if (n == "learned-fast") {
      if (!learned_fast)
        return absl::InvalidArgumentError("method 'learned-fast' needs its checker");
      m.checker = learned_fast;
    } else if (n == "learned-bf16") {
      if (!learned_bf16)
        return absl::InvalidArgumentError("method 'learned-bf16' needs a bf16-full checker");
      m.checker = learned_bf16;
    } else if (n == "learned") {
      if (!learned) return absl::InvalidArgumentError("method 'learned' needs a model");
      m.checker = learned;
    } else if (base == "mc-fcl") {
      m.checker = baselines.mc_fcl.get();
    } else if (base == "mc-fcl-full") {
      m.checker = baselines.mc_fcl.get();
      m.object = ObjectInput::kFullCloud;
    } else if (n == "mc-fcl-tuned") {
      m.checker = baselines.mc_fcl_tuned.get();
    } else if (n == "mc-fcl-tuned-full") {
      m.checker = baselines.mc_fcl_tuned.get();
      m.object = ObjectInput::kFullCloud;
    } else if (base == "mc-sdf-scene") {
      m.checker = baselines.mc_sdf_scene.get();
    } else if (base == "mc-sdf-object") {
      m.checker = baselines.mc_sdf_object.get();
    } else if (n == "mc-fcl-fill") {
      m.checker = baselines.mc_fcl_fill.get();
    } else {
      m.checker = baselines.ground_truth.get();
      m.scene = SceneInput::kTrueMeshes;
      m.object = ObjectInput::kTrueMesh;
      m.meshes = baselines.ground_truth_meshes.get();
      m.reference = true;
    }
    methods.push_back(m);
  }
  return methods;
}

}  // namespace scn::benchmarks
