#include "core/baselines/sdf_checker.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "absl/strings/str_cat.h"
#include "absl/strings/str_format.h"
#include "core/common/stopwatch.h"

namespace scn::baselines {
namespace {

constexpr int64_t kMinPosesPerThread = 64;
// Bucket side for the scene points of mc-sdf-object (m): objects are 5 to
// 30 cm across, so a query sphere covers tens of buckets, not thousands.
constexpr double kBucket = 0.025;

enum class Variant { kScene, kObject };
const char* VariantName(Variant v) {
  return v == Variant::kScene ? "mc-sdf-scene" : "mc-sdf-object";
}

class SdfScene final : public SceneEncoding {
 public:
  size_t bytes() const override {
    return sizeof(*this) + field.bytes() + bucket_start.size() * sizeof(int32_t) +
           points.size() * sizeof(float);
  }
  Variant variant = Variant::kScene;
  ScalarGrid field;  // in M
  // mc-sdf-object: kept points (n x 3) sorted by bucket; bucket b holds
  // points [bucket_start[b], bucket_start[b + 1]).
  Vec3 bucket_origin = Vec3::Zero();
  Eigen::Vector3i bucket_dims = Eigen::Vector3i::Zero();
  std::vector<int32_t> bucket_start;
  std::vector<float> points;
};

class SdfObject final : public ObjectEncoding {
 public:
  size_t bytes() const override {
    return sizeof(*this) + field.bytes() + points_O.size() * sizeof(float);
  }
  Variant variant = Variant::kScene;
  std::vector<float> points_O;           // mc-sdf-scene: the query points, n x 3
  ScalarGrid field;                      // mc-sdf-object: in O
  double sphere_radius = 0;              // around centroid_O, bounds {field < 0}
  Vec3 representative_O = Vec3::Zero();  // cloud point nearest the centroid
};

absl::Status ValidateOptions(const McSdfOptions& o) {
  absl::Status st = ValidatePointFieldOptions(o.scene_field);
  if (!st.ok()) return absl::InvalidArgumentError(absl::StrCat("scene_field: ", st.message()));
  st = ValidatePointFieldOptions(o.object_field);
  if (!st.ok()) return absl::InvalidArgumentError(absl::StrCat("object_field: ", st.message()));
  if (st = ValidateVolume(o.volume_M); !st.ok()) return st;
  if (o.max_object_points < 1) return absl::InvalidArgumentError("max_object_points must be >= 1");
  if (o.threads < 0)
    return absl::InvalidArgumentError("threads must be >= 0 (0: hardware threads)");
  return absl::OkStatus();
}

CheckerCapabilities Capabilities(Variant v, const McSdfOptions& o) {
  CheckerCapabilities c;
  c.name = VariantName(v);
  c.exact = false;
  c.probabilistic = true;
  c.default_threshold = 0.5;
  c.volume_M = o.volume_M;
  return c;
}

// sigmoid(-x), pinned to the right side of 0.5 so that p > 0.5 iff x < 0.
float Score(double x) {
  float p = static_cast<float>(1.0 / (1.0 + std::exp(x)));
  if (x < 0) return std::max(p, std::nextafter(0.5f, 1.0f));
  return std::min(p, 0.5f);
}

bool InVolume(const float* p, const Aabb& v) {
  for (int a = 0; a < 3; ++a)
    if (!(p[a] >= v.min[a] && p[a] < v.max[a])) return false;
  return true;
}

absl::StatusOr<std::shared_ptr<const SceneEncoding>> EncodeSdfScene(Variant variant,
                                                                    const McSdfOptions& options,
                                                                    const float* cloud_M,
                                                                    int64_t n) {
  const auto t0 = SteadyClock::now();
  std::vector<float> kept;
  kept.reserve(3 * n);
  Aabb bounds{Vec3::Constant(std::numeric_limits<double>::infinity()),
              Vec3::Constant(-std::numeric_limits<double>::infinity())};
  for (int64_t i = 0; i < n; ++i) {
    const float* p = cloud_M + 3 * i;
    if (!InVolume(p, options.volume_M)) continue;
    kept.insert(kept.end(), p, p + 3);
    const Vec3 q(p[0], p[1], p[2]);
    bounds.min = bounds.min.cwiseMin(q);
    bounds.max = bounds.max.cwiseMax(q);
  }
  const int64_t m = static_cast<int64_t>(kept.size() / 3);
  if (m == 0)
    return absl::InvalidArgumentError(
        absl::StrCat(VariantName(variant), ": no scene point lies inside the volume"));
  auto enc = std::make_shared<SdfScene>();
  enc->variant = variant;
  Aabb field_bounds = bounds;
  if (options.scene_field.fill_below)
    field_bounds.min.z() = std::min(field_bounds.min.z(), options.volume_M.min.z());
  auto field = BuildPointField(kept.data(), m, field_bounds, options.scene_field);
  if (!field.ok()) return field.status();
  enc->field = *std::move(field);
  if (variant == Variant::kObject) {
    enc->bucket_origin = bounds.min;
    for (int a = 0; a < 3; ++a)
      enc->bucket_dims[a] = static_cast<int>(std::floor(bounds.extent()[a] / kBucket)) + 1;
    const int64_t buckets =
        int64_t{enc->bucket_dims.x()} * enc->bucket_dims.y() * enc->bucket_dims.z();
    auto bucket_of = [&](const float* p) {
      int c[3];
      for (int a = 0; a < 3; ++a)
        c[a] = std::clamp(static_cast<int>((p[a] - enc->bucket_origin[a]) / kBucket), 0,
                          enc->bucket_dims[a] - 1);
      return (int64_t{c[2]} * enc->bucket_dims.y() + c[1]) * enc->bucket_dims.x() + c[0];
    };
    enc->bucket_start.assign(buckets + 1, 0);
    std::vector<int64_t> of(m);
    for (int64_t i = 0; i < m; ++i) {
      of[i] = bucket_of(&kept[3 * i]);
      ++enc->bucket_start[of[i] + 1];
    }
    for (int64_t b = 0; b < buckets; ++b) enc->bucket_start[b + 1] += enc->bucket_start[b];
    std::vector<int32_t> fill(enc->bucket_start.begin(), enc->bucket_start.end() - 1);
    enc->points.resize(3 * m);
    for (int64_t i = 0; i < m; ++i)
      std::copy_n(&kept[3 * i], 3, &enc->points[3 * static_cast<size_t>(fill[of[i]]++)]);
  }
  enc->points_in = n;
  enc->points_kept = m;
  enc->points_outside = n - m;
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const SceneEncoding>(std::move(enc));
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> EncodeSdfObject(Variant variant,
                                                                      const McSdfOptions& options,
                                                                      const float* cloud_O,
                                                                      int64_t n) {
  const auto t0 = SteadyClock::now();
  auto enc = std::make_shared<SdfObject>();
  enc->variant = variant;
  Vec3 c = Vec3::Zero();
  Aabb bounds{Vec3::Constant(std::numeric_limits<double>::infinity()),
              Vec3::Constant(-std::numeric_limits<double>::infinity())};
  for (int64_t i = 0; i < n; ++i) {
    const Vec3 p(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]);
    c += p;
    bounds.min = bounds.min.cwiseMin(p);
    bounds.max = bounds.max.cwiseMax(p);
  }
  c /= static_cast<double>(n);
  enc->centroid_O = c;
  enc->points_in = n;
  if (variant == Variant::kScene) {
    const int64_t m = std::min(n, options.max_object_points);
    enc->points_O.resize(3 * m);
    for (int64_t s = 0; s < m; ++s)
      std::copy_n(cloud_O + 3 * (s * n / m), 3, &enc->points_O[3 * s]);
  } else {
    auto field = BuildPointField(cloud_O, n, bounds, options.object_field);
    if (!field.ok()) return field.status();
    enc->field = *std::move(field);
    const ScalarGrid& g = enc->field;
    double r2 = -1;
    for (int k = 0; k < g.dims.z(); ++k)
      for (int j = 0; j < g.dims.y(); ++j)
        for (int i = 0; i < g.dims.x(); ++i)
          if (g.at(i, j, k) < 0) r2 = std::max(r2, (g.Node(i, j, k) - c).squaredNorm());
    // Trilinear values are negative only in cells with a negative node.
    enc->sphere_radius = r2 < 0 ? 0.0 : std::sqrt(r2) + std::sqrt(3.0) * g.pitch;
    double best = std::numeric_limits<double>::infinity();
    for (int64_t i = 0; i < n; ++i) {
      const Vec3 p(cloud_O[3 * i], cloud_O[3 * i + 1], cloud_O[3 * i + 2]);
      if ((p - c).squaredNorm() < best) {
        best = (p - c).squaredNorm();
        enc->representative_O = p;
      }
    }
  }
  enc->encode_seconds = SecondsSince(t0);
  return std::shared_ptr<const ObjectEncoding>(std::move(enc));
}

absl::Status ScoreSdfPoses(Variant variant, const McSdfOptions& options,
                           const SceneEncoding& scene_in, const ObjectEncoding& object_in,
                           const float* poses, int64_t n, float* probabilities,
                           uint8_t* out_of_volume) {
  const auto* scene = dynamic_cast<const SdfScene*>(&scene_in);
  const auto* object = dynamic_cast<const SdfObject*>(&object_in);
  if (scene == nullptr || object == nullptr || scene->variant != variant ||
      object->variant != variant)
    return absl::InvalidArgumentError(absl::StrCat(VariantName(variant),
                                                   ": the encodings were not made by an ",
                                                   VariantName(variant), " checker"));
  const Aabb& volume = options.volume_M;
  const double scene_pitch = scene->field.pitch;
  const double object_pitch = object->field.pitch;

  // Smallest scene-field value over the moved object points.
  auto scene_variant = [&](const float* row) {
    float m = ScalarGrid::kOutside;
    const std::vector<float>& q = object->points_O;
    for (size_t s = 0; s < q.size(); s += 3) {
      const float x = row[0] * q[s] + row[1] * q[s + 1] + row[2] * q[s + 2] + row[9];
      const float y = row[3] * q[s] + row[4] * q[s + 1] + row[5] * q[s + 2] + row[10];
      const float z = row[6] * q[s] + row[7] * q[s + 1] + row[8] * q[s + 2] + row[11];
      m = std::min(m, scene->field.Sample(x, y, z));
    }
    return static_cast<double>(m) / scene_pitch;
  };
  // Smallest object-field value over the nearby scene points, and the
  // containment lookup of the representative point.
  auto object_variant = [&](const float* row) {
    const Pose X_MO = PoseFromRow12(row);
    const Vec3 c_M = X_MO * object->centroid_O;
    const double r = object->sphere_radius, r2 = r * r;
    const Eigen::Matrix3f R_OM = X_MO.linear().transpose().cast<float>();
    const Eigen::Vector3f t_M = X_MO.translation().cast<float>();
    float m = ScalarGrid::kOutside;
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
      lo[a] = std::max(
          0, static_cast<int>(std::floor((c_M[a] - r - scene->bucket_origin[a]) / kBucket)));
      hi[a] =
          std::min(scene->bucket_dims[a] - 1,
                   static_cast<int>(std::floor((c_M[a] + r - scene->bucket_origin[a]) / kBucket)));
    }
    const Eigen::Vector3f c_Mf = c_M.cast<float>();
    const float r2f = static_cast<float>(r2);
    for (int k = lo[2]; k <= hi[2]; ++k)
      for (int j = lo[1]; j <= hi[1]; ++j) {
        const int64_t row_start =
            (int64_t{k} * scene->bucket_dims.y() + j) * scene->bucket_dims.x();
        const int32_t b = scene->bucket_start[row_start + lo[0]];
        const int32_t e = scene->bucket_start[row_start + hi[0] + 1];
        for (int32_t s = b; s < e; ++s) {
          const Eigen::Map<const Eigen::Vector3f> p(&scene->points[3 * static_cast<size_t>(s)]);
          if ((p - c_Mf).squaredNorm() > r2f) continue;
          const Eigen::Vector3f p_O = R_OM * (p - t_M);
          m = std::min(m, object->field.Sample(p_O.x(), p_O.y(), p_O.z()));
        }
      }
    const double contained = scene->field.Sample(X_MO * object->representative_O);
    return std::min(static_cast<double>(m) / object_pitch, contained / scene_pitch);
  };

  return ScorePosesInVolume(
      poses, n, object->centroid_O, volume, options.threads, kMinPosesPerThread,
      variant == Variant::kScene ? "mc-sdf-scene" : "mc-sdf-object", probabilities,
      out_of_volume, [&](const float* row) {
        return Score(variant == Variant::kScene ? scene_variant(row) : object_variant(row));
      });
}

}  // namespace

// ---------------------------------------------------------------- mc-sdf-scene

absl::StatusOr<std::unique_ptr<McSdfSceneChecker>> McSdfSceneChecker::Create(
    const McSdfOptions& options) {
  absl::Status st = ValidateOptions(options);
  if (!st.ok()) return st;
  return std::unique_ptr<McSdfSceneChecker>(new McSdfSceneChecker(options));
}

CheckerCapabilities McSdfSceneChecker::capabilities() const {
  return Capabilities(Variant::kScene, options_);
}

absl::StatusOr<std::shared_ptr<const SceneEncoding>> McSdfSceneChecker::DoEncodeScene(
    const float* cloud_M, int64_t n) const {
  return EncodeSdfScene(Variant::kScene, options_, cloud_M, n);
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> McSdfSceneChecker::DoEncodeObject(
    const float* cloud_O, int64_t n) const {
  return EncodeSdfObject(Variant::kScene, options_, cloud_O, n);
}

absl::Status McSdfSceneChecker::DoScorePoses(const SceneEncoding& scene,
                                             const ObjectEncoding& object, const float* poses,
                                             int64_t n, float* probabilities,
                                             uint8_t* out_of_volume) const {
  return ScoreSdfPoses(Variant::kScene, options_, scene, object, poses, n, probabilities,
                       out_of_volume);
}

// ---------------------------------------------------------------- mc-sdf-object

absl::StatusOr<std::unique_ptr<McSdfObjectChecker>> McSdfObjectChecker::Create(
    const McSdfOptions& options) {
  absl::Status st = ValidateOptions(options);
  if (!st.ok()) return st;
  return std::unique_ptr<McSdfObjectChecker>(new McSdfObjectChecker(options));
}

CheckerCapabilities McSdfObjectChecker::capabilities() const {
  return Capabilities(Variant::kObject, options_);
}

absl::StatusOr<std::shared_ptr<const SceneEncoding>> McSdfObjectChecker::DoEncodeScene(
    const float* cloud_M, int64_t n) const {
  return EncodeSdfScene(Variant::kObject, options_, cloud_M, n);
}

absl::StatusOr<std::shared_ptr<const ObjectEncoding>> McSdfObjectChecker::DoEncodeObject(
    const float* cloud_O, int64_t n) const {
  return EncodeSdfObject(Variant::kObject, options_, cloud_O, n);
}

absl::Status McSdfObjectChecker::DoScorePoses(const SceneEncoding& scene,
                                              const ObjectEncoding& object, const float* poses,
                                              int64_t n, float* probabilities,
                                              uint8_t* out_of_volume) const {
  return ScoreSdfPoses(Variant::kObject, options_, scene, object, poses, n, probabilities,
                       out_of_volume);
}

}  // namespace scn::baselines
