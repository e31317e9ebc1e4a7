#include "core/engine/learned_checker.h"

#include <algorithm>
#include <array>
#include <atomic>
#include <cmath>
#include <limits>
#include <optional>
#include <vector>

#include "absl/container/inlined_vector.h"
#include "absl/strings/str_cat.h"
#include "core/common/parallel_for.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/geometry/distance_bound_grid.h"
#include "core/common/stopwatch.h"
#include "core/engine/internal/engine_net.h"
#include "core/engine/learned_inputs.h"
#include "core/model/inputs.h"

namespace scn {
namespace {

using internal::EngineNet;
using internal::Scratch;

// Poses per classifier block (measured: 128 beats 32, 64 and 256 for both
// presets; the block's activations, 128 x h1 floats, stay in L2).
constexpr int kBlock = 128;

class LearnedSceneEncoding final : public SceneEncoding {
 public:
  size_t bytes() const override {
    return sizeof(*this) + vox_term.size() * sizeof(float) + (free_space ? free_space->bytes() : 0);
  }
  uint32_t fingerprint = 0;
  internal::AlignedArray<float> vox_term;  // coarse voxels x h1
  // With the free-space skip: bounds on the distance to the scene's points
  // in the volume (LearnedCheckerOptions::free_space_margin).
  std::optional<DistanceBoundGrid> free_space;
};

class LearnedObjectEncoding final : public ObjectEncoding {
 public:
  size_t bytes() const override { return sizeof(*this) + obj_term.size() * sizeof(float); }
  uint32_t fingerprint = 0;
  internal::AlignedArray<float> obj_term;  // h1
  // Spheres in O covering every given point (the free-space skip's bound).
  std::vector<Vec3> cover_centres_O;
  std::vector<double> cover_radii;
};

// Up to kCoverSpheres spheres that hold every point of cloud_O: centres by
// farthest-point sampling, each point to its nearest centre, a radius per
// centre. Elongated links are covered far more tightly than by one sphere.
constexpr int kCoverSpheres = 8;
void CoverWithSpheres(const float* cloud_O, int64_t n, std::vector<Vec3>* centres,
                      std::vector<double>* radii) {
  centres->clear();
  radii->clear();
  if (n == 0) return;
  auto point = [cloud_O](int64_t i) {
    return Vec3(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]);
  };
  std::vector<double> d2(n, std::numeric_limits<double>::infinity());
  std::vector<int> owner(n, 0);
  int64_t next = 0;
  for (int k = 0; k < kCoverSpheres; ++k) {
    centres->push_back(point(next));
    double far = -1;
    for (int64_t i = 0; i < n; ++i) {
      const double d = (point(i) - centres->back()).squaredNorm();
      if (d < d2[i]) {
        d2[i] = d;
        owner[i] = k;
      }
      if (d2[i] > far) {
        far = d2[i];
        next = i;
      }
    }
    if (far <= 0) break;  // every point is a centre
  }
  radii->assign(centres->size(), 0.0);
  for (int64_t i = 0; i < n; ++i)
    (*radii)[owner[i]] = std::max((*radii)[owner[i]], std::sqrt(d2[i]));
}

// The free-space skip of one scene and object: a pose is skipped when, for
// every covering sphere, the scene's distance bound at its centre exceeds
// its radius plus the margin.
struct FreeSpaceSkip {
  const DistanceBoundGrid* grid = nullptr;  // null: off
  const LearnedObjectEncoding* object = nullptr;
  double margin = 0;
  bool Skips(const float* p) const {
    if (grid == nullptr) return false;
    for (size_t k = 0; k < object->cover_centres_O.size(); ++k) {
      const Vec3& c = object->cover_centres_O[k];
      double t[3];
      for (int r = 0; r < 3; ++r)
        t[r] = p[3 * r] * c.x() + p[3 * r + 1] * c.y() + p[3 * r + 2] * c.z() + p[9 + r];
      if (grid->LowerBound(t) <= object->cover_radii[k] + margin) return false;
    }
    return true;
  }
};

inline float Sigmoid(float x) { return 1.0f / (1.0f + std::exp(-x)); }

// Scores poses[stride * i + offset] for i in [b, e) (rows of 12 floats)
// against one object; outputs at the same indices.
struct PoseRange {
  const float* poses;
  int64_t stride, offset;  // pose i is row stride * i + offset
  float* probabilities;
  uint8_t* out_of_volume;
};

void ScoreRange(const EngineNet& net, const QueryGeometry& g, int block, bool bf16,
                const internal::Bf16Refine& refine, const LearnedSceneEncoding& scene,
                const LearnedObjectEncoding& object, const FreeSpaceSkip& skip,
                const PoseRange& r, int64_t b, int64_t e, std::atomic<int64_t>* skipped,
                std::atomic<int64_t>* scored) {
  Scratch& s = internal::ThreadScratch();
  int64_t skips = 0, network = 0;
  if (s.features.size() < static_cast<size_t>(block) * 9) s.features.resize(block * 9);
  if (s.voxel.size() < static_cast<size_t>(block)) s.voxel.resize(block);
  if (s.index.size() < static_cast<size_t>(block)) s.index.resize(block);
  if (s.logits.size() < static_cast<size_t>(block)) s.logits.resize(block);
  for (int64_t b0 = b; b0 < e; b0 += block) {
    const int64_t e0 = std::min(e, b0 + block);
    int m = 0;
    for (int64_t i = b0; i < e0; ++i) {
      const int64_t row = r.stride * i + r.offset;
      const float* pose = r.poses + 12 * row;
      if (PoseFeatures(g, pose, object.centroid_O, &s.features[9 * m], &s.voxel[m])) {
        r.out_of_volume[row] = 0;
        if (skip.Skips(pose)) {
          r.probabilities[row] = 0.0f;
          ++skips;
          continue;
        }
        s.index[m++] = static_cast<int32_t>(i - b0);
      } else {
        r.out_of_volume[row] = 1;
        r.probabilities[row] = 0.0f;
      }
    }
    if (m == 0) continue;
    network += m;
    net.ScoreBlock(m, s.features.data(), s.voxel.data(), object.obj_term.data(),
                   scene.vox_term.data(), bf16, s, s.logits.data());
    int near = 0;
    for (int j = 0; j < m; ++j) {
      const float p = Sigmoid(s.logits[j]);
      r.probabilities[r.stride * (b0 + s.index[j]) + r.offset] = p;
      if (bf16 && refine.margin > 0 && refine.Near(p)) {
        // Compact in place: entry `near` <= j is no longer needed.
        std::copy_n(&s.features[9 * j], 9, &s.features[9 * near]);
        s.voxel[near] = s.voxel[j];
        s.index[near++] = s.index[j];
      }
    }
    if (near == 0) continue;
    net.ScoreBlock(near, s.features.data(), s.voxel.data(), object.obj_term.data(),
                   scene.vox_term.data(), /*bf16=*/false, s, s.logits.data());
    for (int j = 0; j < near; ++j)
      r.probabilities[r.stride * (b0 + s.index[j]) + r.offset] = Sigmoid(s.logits[j]);
  }
  if (skips > 0) skipped->fetch_add(skips, std::memory_order_relaxed);
  if (network > 0) scored->fetch_add(network, std::memory_order_relaxed);
}

internal::Bf16Refine MakeRefine(const LearnedCheckerOptions& o, const ModelConfig& c) {
  internal::Bf16Refine r;
  r.margin = static_cast<float>(o.bf16_refine_margin);
  if (o.bf16_refine_thresholds.empty()) {
    // The model's default and every operating point its card stored for the
    // planner: bf16 then decides as float32 at each threshold a planner
    // reads from the file, not only at the default.
    for (double t : {c.default_threshold, c.planner_threshold, c.planner_gripper_threshold,
                     c.planner_configuration_threshold, c.planner_mppi_threshold}) {
      const float f = static_cast<float>(t);
      if (t > 0 && std::find(r.thresholds.begin(), r.thresholds.end(), f) == r.thresholds.end())
        r.thresholds.push_back(f);
    }
  } else {
    for (double t : o.bf16_refine_thresholds) r.thresholds.push_back(static_cast<float>(t));
  }
  return r;
}

}  // namespace

absl::StatusOr<EnginePrecision> ParseEnginePrecision(const std::string& name) {
  if (name == "float32" || name == "fp32") return EnginePrecision::kFloat32;
  if (name == "bf16") return EnginePrecision::kBf16;
  if (name == "bf16-full") return EnginePrecision::kBf16Full;
  if (name == "auto") return EnginePrecision::kAuto;
  return absl::InvalidArgumentError(
      absl::StrCat("unknown precision '", name, "' (known: float32, bf16, bf16-full, auto)"));
}

std::string EnginePrecisionName(EnginePrecision p) {
  switch (p) {
    case EnginePrecision::kBf16:
      return "bf16";
    case EnginePrecision::kBf16Full:
      return "bf16-full";
    case EnginePrecision::kAuto:
      return "auto";
    default:
      return "float32";
  }
}

LearnedChecker::~LearnedChecker() = default;

absl::StatusOr<std::unique_ptr<LearnedChecker>> LearnedChecker::Load(
    const std::string& model_path, const LearnedCheckerOptions& options) {
  auto file = ReadModelFile(model_path);
  if (!file.ok()) return file.status();
  return FromModelFile(*std::move(file), options, model_path);
}

absl::StatusOr<std::unique_ptr<LearnedChecker>> LearnedChecker::FromModelFile(
    ModelFile file, const LearnedCheckerOptions& options, const std::string& source) {
  if (options.threads < 0 || options.threads > 256)
    return absl::InvalidArgumentError(
        absl::StrCat("threads must be in [0, 256] (0 = all), got ", options.threads));
  if (options.max_scene_points < 0)
    return absl::InvalidArgumentError(
        absl::StrCat("max_scene_points must be >= 0 (0: the model's), got ",
                     options.max_scene_points));
  if (!(options.bf16_refine_margin >= 0 && options.bf16_refine_margin <= 1))
    return absl::InvalidArgumentError("bf16_refine_margin must lie in [0, 1]");
  for (double t : options.bf16_refine_thresholds)
    if (!(t >= 0 && t <= 1))
      return absl::InvalidArgumentError("bf16 refine thresholds must lie in [0, 1]");
  if (!(options.free_space_margin <= 10) ||
      !(options.free_space_cell >= 0.002 && options.free_space_cell <= 0.5))
    return absl::InvalidArgumentError(
        "free_space_margin must be a number <= 10 m (below 0: off) and free_space_cell in "
        "[0.002, 0.5] m");
  const uint32_t fingerprint = ModelFingerprint(file);
  auto loaded = LoadModelFromFile(std::move(file), source);
  if (!loaded.ok()) return loaded.status();
  LearnedCheckerOptions resolved = options;
  const internal::KernelTable* avx2 = internal::Avx2Kernels();
  if (options.kernels == EngineKernels::kAvx2 && avx2 == nullptr)
    return absl::FailedPreconditionError("AVX2 kernels need a CPU with AVX2 and FMA");
  const internal::KernelTable& kernels =
      options.kernels == EngineKernels::kGeneric ? internal::GenericKernels()
      : options.kernels == EngineKernels::kAvx2  ? *avx2
                                                 : internal::Kernels();
  if (resolved.precision == EnginePrecision::kAuto) {
    // Emulated bf16 (generic kernels) is slower than float32: auto takes
    // bf16 only where the CPU runs it natively and the widths allow it.
    resolved.precision = kernels.native_bf16 && EngineNet::ClassifierAllowsBf16(loaded->config)
                             ? EnginePrecision::kBf16
                             : EnginePrecision::kFloat32;
  }
  const bool bf16 = resolved.precision != EnginePrecision::kFloat32;
  if (bf16 && !kernels.native_bf16 && options.kernels != EngineKernels::kGeneric)
    return absl::FailedPreconditionError(
        "bf16 precision needs a CPU with AVX512_BF16 (use float32)");
  auto net = EngineNet::Create(loaded->config, loaded->file, bf16,
                               resolved.precision == EnginePrecision::kBf16Full);
  if (!net.ok())
    return absl::InvalidArgumentError(absl::StrCat(source, ": ", net.status().message()));
  std::unique_ptr<LearnedChecker> checker(new LearnedChecker());
  checker->options_ = resolved;
  checker->fingerprint_ = fingerprint;
  checker->net_ = *std::move(net);
  checker->net_->set_kernels(&kernels);
  checker->refine_ = std::make_unique<internal::Bf16Refine>(MakeRefine(resolved, loaded->config));
  checker->pool_ = std::make_unique<ThreadPool>(ResolveThreads(options.threads));
  return checker;
}

CheckerCapabilities LearnedChecker::capabilities() const {
  CheckerCapabilities c;
  c.name = "learned";
  c.exact = false;
  c.probabilistic = true;
  c.default_threshold = net_->config().default_threshold;
  c.volume_M.min = net_->config().volume_lower;
  c.volume_M.max = net_->config().volume_upper;
  return c;
}

const ModelConfig& LearnedChecker::config() const { return net_->config(); }
int LearnedChecker::threads() const { return pool_->threads(); }
int64_t LearnedChecker::scene_point_budget() const {
  const int64_t model = net_->config().scene_points;
  return options_.max_scene_points > 0 ? std::min<int64_t>(options_.max_scene_points, model)
                                       : model;
}
std::string LearnedChecker::kernel_name() const { return net_->kernels().name; }

absl::StatusOr<std::shared_ptr<const SceneEncoding>> LearnedChecker::DoEncodeScene(
    const float* cloud_M, int64_t n) const {
  const auto t0 = SteadyClock::now();
  thread_local SortedScene sorted;
  SampleScene(net_->config(), scene_point_budget(), options_.sampling_seed, cloud_M, n, &sorted);
  const int64_t keep = sorted.size();
  const int64_t total = sorted.in_volume;
  auto enc = std::make_shared<LearnedSceneEncoding>();
  enc->fingerprint = fingerprint_;
  enc->points_in = n;
  enc->points_kept = keep;
  enc->points_outside = n - total;
  enc->vox_term.Resize(static_cast<size_t>(net_->coarse_voxels()) * net_->h1());
  net_->EncodeScene(sorted, *pool_, enc->vox_term.data());
  if (options_.free_space_margin >= 0) {
    // Every point the volume holds, not only the sampled ones: the bound
    // must hold for all that the model was given.
    SCN_ASSIGN_OR_RETURN(DistanceBoundGrid grid,
                         DistanceBoundGrid::Build(cloud_M, n, QueryGeometryOf(net_->config()).volume,
                                                  options_.free_space_cell));
    enc->free_space = std::move(grid);
  }
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const SceneEncoding>(std::move(enc));
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> LearnedChecker::DoEncodeObject(
    const float* cloud_O, int64_t n) const {
  const auto t0 = SteadyClock::now();
  const ModelConfig& c = net_->config();
  auto sampled = SampleObject(c, options_.sampling_seed, cloud_O, n);
  if (!sampled.ok()) return sampled.status();
  const Vec3 centroid = sampled->centroid_O;
  auto input = PrepareObject(c, sampled->centred);
  if (!input.ok()) return input.status();
  auto enc = std::make_shared<LearnedObjectEncoding>();
  enc->fingerprint = fingerprint_;
  enc->centroid_O = centroid;
  enc->points_in = n;
  if (options_.free_space_margin >= 0)
    CoverWithSpheres(cloud_O, n, &enc->cover_centres_O, &enc->cover_radii);
  enc->obj_term.Resize(net_->h1());
  net_->EncodeObject(*input, *pool_, enc->obj_term.data());
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const ObjectEncoding>(std::move(enc));
}

namespace {

template <typename Enc, typename Base>
absl::StatusOr<const Enc*> Cast(const Base& base, uint32_t fingerprint, const char* what) {
  const Enc* e = dynamic_cast<const Enc*>(&base);
  if (e == nullptr)
    return absl::InvalidArgumentError(
        absl::StrCat(what, " encoding was not made by a learned checker"));
  if (e->fingerprint != fingerprint)
    return absl::InvalidArgumentError(
        absl::StrCat(what, " encoding was made with a different model"));
  return e;
}

FreeSpaceSkip SkipFor(const LearnedCheckerOptions& o, const LearnedSceneEncoding& scene,
                      const LearnedObjectEncoding& object) {
  FreeSpaceSkip skip;
  if (o.free_space_margin >= 0 && scene.free_space) {
    skip.grid = &*scene.free_space;
    skip.object = &object;
    skip.margin = o.free_space_margin;
  }
  return skip;
}

}  // namespace

absl::Status LearnedChecker::DoScorePoses(const SceneEncoding& scene_base,
                                          const ObjectEncoding& object_base, const float* poses,
                                          int64_t n, float* probabilities,
                                          uint8_t* out_of_volume) const {
  SCN_ASSIGN_OR_RETURN(const LearnedSceneEncoding* scene,
                       (Cast<LearnedSceneEncoding>(scene_base, fingerprint_, "scene")));
  SCN_ASSIGN_OR_RETURN(const LearnedObjectEncoding* object,
                       (Cast<LearnedObjectEncoding>(object_base, fingerprint_, "object")));
  const QueryGeometry g = QueryGeometryOf(net_->config());
  const bool bf16 = options_.precision != EnginePrecision::kFloat32;
  const PoseRange r{poses, 1, 0, probabilities, out_of_volume};
  const FreeSpaceSkip skip = SkipFor(options_, *scene, *object);
  pool_->ParallelFor(n, kBlock, [&](int64_t b, int64_t e) {
    ScoreRange(*net_, g, kBlock, bf16, *refine_, *scene, *object, skip, r, b, e, &free_space_skips_, &network_poses_);
  });
  return absl::OkStatus();
}

absl::Status LearnedChecker::DoScoreLinks(const SceneEncoding& scene_base,
                                          const ObjectEncoding* const* links, int num_links,
                                          const float* poses, int64_t num_configs,
                                          float* probabilities, uint8_t* out_of_volume) const {
  SCN_ASSIGN_OR_RETURN(const LearnedSceneEncoding* scene,
                       (Cast<LearnedSceneEncoding>(scene_base, fingerprint_, "scene")));
  absl::InlinedVector<const LearnedObjectEncoding*, 16> objs(num_links);
  for (int l = 0; l < num_links; ++l) {
    SCN_ASSIGN_OR_RETURN(objs[l], (Cast<LearnedObjectEncoding>(*links[l], fingerprint_, "link")));
  }
  if (num_configs == 0) return absl::OkStatus();
  const QueryGeometry g = QueryGeometryOf(net_->config());
  const bool bf16 = options_.precision != EnginePrecision::kFloat32;
  // Work items: (link, block of configurations), so each block shares one
  // object term and the layer products stay batched.
  const int64_t blocks = (num_configs + kBlock - 1) / kBlock;
  pool_->ParallelFor(blocks * num_links, 1, [&](int64_t b, int64_t e) {
    for (int64_t it = b; it < e; ++it) {
      const int l = static_cast<int>(it / blocks);
      const int64_t q0 = (it % blocks) * kBlock, q1 = std::min(num_configs, q0 + kBlock);
      const PoseRange r{poses, num_links, l, probabilities, out_of_volume};
      ScoreRange(*net_, g, kBlock, bf16, *refine_, *scene, *objs[l],
                 SkipFor(options_, *scene, *objs[l]), r, q0, q1, &free_space_skips_, &network_poses_);
    }
  });
  return absl::OkStatus();
}

}  // namespace scn
