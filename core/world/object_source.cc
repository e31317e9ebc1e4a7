// Objects for scenes: procedural shapes and user meshes, each moved to its
// centre-of-mass frame with its stable resting poses.

#include <algorithm>
#include <cctype>
#include <filesystem>
#include <map>
#include <system_error>
#include <utility>

#include "absl/strings/str_format.h"
#include "core/common/status.h"
#include "core/geometry/mesh_io.h"
#include "core/geometry/mesh_properties.h"
#include "core/world/shapes.h"

namespace scn {
namespace {

// Stable poses less likely than this are dropped (a resting pose the
// object almost never takes only slows scene sampling down).
constexpr double kMinStablePoseProbability = 0.005;
constexpr double kMinUserSide = 0.005;  // metres
constexpr double kMaxUserSide = 0.6;
// Retries of MakeProceduralObject with fresh seeds before Sample gives up.
constexpr int kMaxProceduralAttempts = 16;

// True when every undirected edge is used by exactly two faces.
bool IsClosed(const TriangleMesh& mesh) {
  std::map<std::pair<int32_t, int32_t>, int> edge_count;
  for (Eigen::Index f = 0; f < mesh.num_faces(); ++f) {
    for (int k = 0; k < 3; ++k) {
      const int32_t a = mesh.faces(f, k), b = mesh.faces(f, (k + 1) % 3);
      ++edge_count[{std::min(a, b), std::max(a, b)}];
    }
  }
  for (const auto& entry : edge_count) {
    if (entry.second != 2) return false;
  }
  return true;
}

void TranslateVertices(const Vec3& t, TriangleMesh* mesh) {
  mesh->vertices.rowwise() += t.transpose();
}

// Keeps the poses at or above the threshold (the most likely one always)
// and renormalises their probabilities to sum to 1.
std::vector<StablePose> PruneStablePoses(std::vector<StablePose> poses) {
  std::sort(poses.begin(), poses.end(),
            [](const StablePose& a, const StablePose& b) { return a.probability > b.probability; });
  std::vector<StablePose> kept;
  for (size_t i = 0; i < poses.size(); ++i) {
    if (i == 0 || poses[i].probability >= kMinStablePoseProbability) kept.push_back(poses[i]);
  }
  double total = 0;
  for (const StablePose& p : kept) total += p.probability;
  for (StablePose& p : kept) {
    p.probability = total > 0 ? p.probability / total : 1.0 / kept.size();
  }
  return kept;
}

// Moves `model->mesh_O` to its centre-of-mass frame and fills bounds and
// stable poses. `support` (same frame as the incoming mesh) is the closed
// solid whose mass properties stand for the mesh: the mesh itself, or its
// hull when the mesh is open.
absl::Status FinishModel(TriangleMesh support, ObjectModel* model) {
  const Vec3 com = ComputeCenterOfMass(support);
  if (!com.allFinite()) return absl::InvalidArgumentError("centre of mass is not finite");
  TranslateVertices(-com, &model->mesh_O);
  TranslateVertices(-com, &support);
  model->bounds_O = ComputeBounds(model->mesh_O);
  SCN_ASSIGN_OR_RETURN(std::vector<StablePose> poses, ComputeStablePoses(support, 0.0));
  if (poses.empty()) return absl::InvalidArgumentError("no stable resting pose");
  model->stable_poses = PruneStablePoses(std::move(poses));
  return absl::OkStatus();
}

std::string Lowercase(std::string s) {
  for (char& c : s) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
  return s;
}

}  // namespace

absl::StatusOr<std::shared_ptr<const ObjectModel>> MakeProceduralObject(ShapeCategory category,
                                                                        uint64_t seed) {
  if (static_cast<int>(category) >= kNumProceduralCategories) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "MakeProceduralObject: category %d is not procedural", static_cast<int>(category)));
  }
  Rng rng(seed);
  auto model = std::make_shared<ObjectModel>();
  model->name = absl::StrFormat("%s-%06d", CategoryName(category), seed);
  model->category = category;
  model->seed = seed;
  model->mesh_O = GenerateShapeMesh(category, rng);
  if (!(ComputeVolume(model->mesh_O) > 0)) {
    return absl::InternalError(
        absl::StrFormat("MakeProceduralObject: %s has no positive volume", model->name));
  }
  // For multi-shell meshes (mug handles, unions) overlapping volume counts
  // twice in the centre of mass; the error is small and accepted.
  const absl::Status status = FinishModel(model->mesh_O, model.get());
  if (!status.ok()) {
    return absl::Status(status.code(), absl::StrFormat("MakeProceduralObject: %s: %s", model->name,
                                                       status.message()));
  }
  return std::shared_ptr<const ObjectModel>(std::move(model));
}

absl::StatusOr<std::shared_ptr<const ObjectModel>> MakeObjectFromMesh(TriangleMesh mesh,
                                                                      const std::string& name,
                                                                      const std::string& path) {
  auto fail = [&](const std::string& reason) {
    return absl::InvalidArgumentError(
        absl::StrFormat("mesh '%s' (%s): %s", name, path.empty() ? "in memory" : path, reason));
  };
  if (mesh.num_vertices() == 0 || mesh.num_faces() == 0) return fail("mesh is empty");
  if (!mesh.vertices.allFinite()) return fail("mesh has NaN or infinite vertex coordinates");
  if (mesh.faces.minCoeff() < 0 || mesh.faces.maxCoeff() >= mesh.num_vertices()) {
    return fail("face index out of range");
  }
  const Aabb bounds = ComputeBounds(mesh);
  const double longest = bounds.extent().maxCoeff();
  if (!(longest >= kMinUserSide && longest <= kMaxUserSide)) {
    return fail(
        absl::StrFormat("longest side %.4g m is outside [%.3g, %.3g] m (units must be metres)",
                        longest, kMinUserSide, kMaxUserSide));
  }
  // An open mesh (common in downloaded models) has no well-defined enclosed
  // volume; its convex hull stands in for mass properties and resting poses.
  TriangleMesh support;
  if (IsClosed(mesh)) {
    const double volume = ComputeVolume(mesh);
    if (volume < 0) {  // inside-out: flip to outward faces
      mesh.faces.col(1).swap(mesh.faces.col(2));
    }
    if (!(std::abs(volume) > 1e-9 * std::pow(longest, 3))) {
      return fail("mesh encloses no volume (flat or degenerate)");
    }
    support = mesh;
  } else {
    absl::StatusOr<TriangleMesh> hull = ComputeConvexHull(mesh);
    if (!hull.ok())
      return fail(std::string("degenerate geometry: ") + std::string(hull.status().message()));
    support = *std::move(hull);
  }
  auto model = std::make_shared<ObjectModel>();
  model->name = name;
  model->category = ShapeCategory::kUser;
  model->seed = 0;
  model->source_path = path;
  model->mesh_O = std::move(mesh);
  const absl::Status status = FinishModel(std::move(support), model.get());
  if (!status.ok()) return fail(std::string(status.message()));
  return std::shared_ptr<const ObjectModel>(std::move(model));
}

absl::StatusOr<std::shared_ptr<ObjectSource>> ObjectSource::Create(
    const ObjectSourceOptions& options) {
  if (!(options.user_fraction >= 0.0 && options.user_fraction <= 1.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("ObjectSource: user_fraction %g is outside [0, 1]", options.user_fraction));
  }
  for (ShapeCategory c : options.categories) {
    if (static_cast<int>(c) >= kNumProceduralCategories) {
      return absl::InvalidArgumentError(
          absl::StrFormat("ObjectSource: category '%s' is not procedural", CategoryName(c)));
    }
  }
  auto source = std::make_shared<ObjectSource>();
  source->options_ = options;
  if (source->options_.categories.empty()) {
    for (int i = 0; i < kNumProceduralCategories; ++i) {
      source->options_.categories.push_back(static_cast<ShapeCategory>(i));
    }
  }
  if (options.objects_dir.empty()) return source;

  namespace fs = std::filesystem;
  const fs::path dir(options.objects_dir);
  std::error_code ec;
  if (!fs::exists(dir, ec)) {
    return absl::NotFoundError(absl::StrFormat(
        "ObjectSource: objects directory '%s' does not exist", options.objects_dir));
  }
  if (!fs::is_directory(dir, ec)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("ObjectSource: '%s' is not a directory", options.objects_dir));
  }
  std::vector<fs::path> files;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    if (!it->is_regular_file(ec)) continue;
    const std::string ext = Lowercase(it->path().extension().string());
    if (ext == ".obj" || ext == ".stl" || ext == ".ply") files.push_back(it->path());
  }
  if (ec) {
    return absl::InvalidArgumentError(
        absl::StrFormat("ObjectSource: cannot list '%s': %s", options.objects_dir, ec.message()));
  }
  if (files.empty()) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "ObjectSource: '%s' holds no .obj, .stl or .ply meshes", options.objects_dir));
  }
  // Sorted by file name, so object indices do not depend on the file system.
  std::sort(files.begin(), files.end(), [](const fs::path& a, const fs::path& b) {
    return a.filename().string() < b.filename().string();
  });
  for (const fs::path& file : files) {
    const std::string path = file.string();
    absl::StatusOr<TriangleMesh> mesh = LoadMesh(path);
    if (!mesh.ok()) {
      return absl::Status(
          mesh.status().code(),
          absl::StrFormat("ObjectSource: cannot load '%s': %s", path, mesh.status().message()));
    }
    absl::StatusOr<std::shared_ptr<const ObjectModel>> model =
        MakeObjectFromMesh(*std::move(mesh), file.stem().string(), path);
    if (!model.ok()) {
      return absl::Status(model.status().code(),
                          absl::StrFormat("ObjectSource: %s", model.status().message()));
    }
    source->user_objects_.push_back(*std::move(model));
  }
  return source;
}

absl::StatusOr<std::shared_ptr<const ObjectModel>> ObjectSource::Sample(Rng& rng) const {
  if (!user_objects_.empty() && rng.Uniform() < options_.user_fraction) {
    const int64_t n = static_cast<int64_t>(user_objects_.size());
    return user_objects_[rng.UniformInt(0, n - 1)];
  }
  const int64_t num_categories = static_cast<int64_t>(options_.categories.size());
  const ShapeCategory category = options_.categories[rng.UniformInt(0, num_categories - 1)];
  absl::Status last_error;
  for (int attempt = 0; attempt < kMaxProceduralAttempts; ++attempt) {
    absl::StatusOr<std::shared_ptr<const ObjectModel>> model =
        MakeProceduralObject(category, rng.NextU64());
    if (model.ok()) return model;
    last_error = model.status();
  }
  return absl::InternalError(
      absl::StrFormat("ObjectSource: %d seeds of category %s failed; last error: %s",
                      kMaxProceduralAttempts, CategoryName(category), last_error.message()));
}

}  // namespace scn
