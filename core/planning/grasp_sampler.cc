#include "core/planning/grasp_sampler.h"

#include <algorithm>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/common/random.h"
#include "core/common/status.h"
#include "core/world/collision.h"

namespace scn::planning {
namespace {

// Hits closer than this to the ray's origin are the origin's own face.
constexpr double kRayEpsilon = 1e-7;
constexpr double kDegenerateArea = 1e-16;
// Standoffs closer than this to max_standoff count as reaching it.
constexpr double kStandoffTolerance = 1e-9;
// More standoffs per approach than this is a mistake (FCL calls per pair).
constexpr int kMaxStandoffSteps = 1000;

// The mesh flattened for repeated ray casts: per face a corner, two edges
// and the unit outward normal.
struct FaceTable {
  std::vector<Vec3> a, e1, e2, normal;
  std::vector<double> cumulative_area;
  double total_area = 0;
};

FaceTable BuildFaceTable(const TriangleMesh& mesh) {
  FaceTable t;
  const int64_t nf = mesh.num_faces();
  t.a.resize(nf);
  t.e1.resize(nf);
  t.e2.resize(nf);
  t.normal.resize(nf);
  t.cumulative_area.resize(nf);
  for (int64_t f = 0; f < nf; ++f) {
    const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Vec3 b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Vec3 c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    const Vec3 cross = (b - a).cross(c - a);
    const double area = 0.5 * cross.norm();
    t.a[f] = a;
    t.e1[f] = b - a;
    t.e2[f] = c - a;
    t.normal[f] = area > kDegenerateArea ? Vec3(cross.normalized()) : Vec3::Zero();
    // Degenerate faces get no area, so they are never sampled.
    t.total_area += area > kDegenerateArea ? area : 0.0;
    t.cumulative_area[f] = t.total_area;
  }
  return t;
}

struct Hit {
  double t;
  int64_t face;
  bool exit;  // the face's normal points along the ray: the ray leaves a shell
};

// Intersections of the whole line origin + t * dir (t of either sign) with
// every face but `skip` (Moller-Trumbore).
void IntersectLine(const FaceTable& faces, const Vec3& origin, const Vec3& dir, int64_t skip,
                   std::vector<Hit>* hits) {
  hits->clear();
  const int64_t nf = static_cast<int64_t>(faces.a.size());
  for (int64_t f = 0; f < nf; ++f) {
    if (f == skip) continue;
    const Vec3 p = dir.cross(faces.e2[f]);
    const double det = faces.e1[f].dot(p);
    if (std::abs(det) < 1e-18) continue;  // parallel to the face
    const double inv = 1.0 / det;
    const Vec3 s = origin - faces.a[f];
    const double u = s.dot(p) * inv;
    if (u < 0.0 || u > 1.0) continue;
    const Vec3 q = s.cross(faces.e1[f]);
    const double v = dir.dot(q) * inv;
    if (v < 0.0 || u + v > 1.0) continue;
    const double t = faces.e2[f].dot(q) * inv;
    hits->push_back({t, f, faces.normal[f].dot(dir) > 0.0});
  }
}

}  // namespace

Pose GraspPose(const Vec3& center_O, const Vec3& axis_O, const Vec3& approach_O) {
  const Vec3 y = axis_O.normalized();
  const Vec3 z = (approach_O - approach_O.dot(y) * y).normalized();
  const Vec3 x = y.cross(z);
  Pose X_OH = Pose::Identity();
  X_OH.linear().col(0) = x;
  X_OH.linear().col(1) = y;
  X_OH.linear().col(2) = z;
  X_OH.translation() = center_O - panda::kTcpOffset * z;
  return X_OH;
}

Pose PreGraspPose(const Pose& X_OH, double offset) {
  Pose X_OP = X_OH;
  X_OP.translation() -= offset * X_OH.linear().col(2);
  return X_OP;
}

absl::StatusOr<std::vector<Grasp>> SampleAntipodalGrasps(const TriangleMesh& mesh_O,
                                                         const Gripper& gripper,
                                                         const AntipodalSamplerOptions& options,
                                                         uint64_t seed) {
  if (mesh_O.empty()) return absl::InvalidArgumentError("SampleAntipodalGrasps: empty mesh");
  if (options.num_grasps < 0 || options.max_attempts < 0 || options.approach_angles < 1 ||
      options.approaches_per_contact < 1 ||
      options.approaches_per_contact > options.approach_angles) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "SampleAntipodalGrasps: need num_grasps >= 0, max_attempts >= 0, approach_angles >= 1 "
        "and 1 <= approaches_per_contact <= approach_angles (got %d, %d, %d, %d)",
        options.num_grasps, options.max_attempts, options.approach_angles,
        options.approaches_per_contact));
  }
  if (!(options.friction_cone_deg >= 0.0 && options.friction_cone_deg < 90.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("SampleAntipodalGrasps: friction cone %g deg is outside [0, 90)",
                        options.friction_cone_deg));
  }
  if (!(options.max_width > options.min_width && options.min_width >= 0.0)) {
    return absl::InvalidArgumentError(
        absl::StrFormat("SampleAntipodalGrasps: need 0 <= min_width < max_width (got %g, %g)",
                        options.min_width, options.max_width));
  }
  if (!(options.standoff_step > 0.0 && std::isfinite(options.standoff_step) &&
        options.max_standoff >= 0.0 && std::isfinite(options.max_standoff) &&
        options.max_standoff / options.standoff_step <= kMaxStandoffSteps)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "SampleAntipodalGrasps: need standoff_step > 0 and max_standoff >= 0, both finite, and "
        "at most %d steps (got %g, %g)",
        kMaxStandoffSteps, options.standoff_step, options.max_standoff));
  }
  const FaceTable faces = BuildFaceTable(mesh_O);
  if (!(faces.total_area > 0.0)) {
    return absl::InvalidArgumentError("SampleAntipodalGrasps: mesh has no area");
  }
  const double cos_cone = std::cos(options.friction_cone_deg * M_PI / 180.0);
  const int attempts = options.max_attempts > 0 ? options.max_attempts : 50 * options.num_grasps;
  const int64_t nf = mesh_O.num_faces();
  // Wider than the open fingers, the pads cannot reach both contacts.
  const double max_width = std::min(options.max_width, gripper.opening());
  // The standoffs tried: 0, step, 2 step, ... and max_standoff last.
  std::vector<double> standoffs;
  for (int k = 0;; ++k) {
    const double d = k * options.standoff_step;
    if (d >= options.max_standoff - kStandoffTolerance) break;
    standoffs.push_back(d);
  }
  standoffs.push_back(options.max_standoff);
  // The object alone: grasps need only be free of what they grasp here.
  CollisionScene object_scene;
  object_scene.AddObject(CollisionMesh::Create(mesh_O), Pose::Identity());

  Rng rng(seed);
  std::vector<Grasp> grasps;
  std::vector<Hit> hits;
  for (int attempt = 0; attempt < attempts && static_cast<int>(grasps.size()) < options.num_grasps;
       ++attempt) {
    // Every attempt draws the same number of values, so attempt k's point
    // does not depend on earlier outcomes.
    const double u_face = rng.Uniform() * faces.total_area;
    double r1 = rng.Uniform(), r2 = rng.Uniform();
    const double angle0 = rng.Uniform(0.0, 2.0 * M_PI);
    const int64_t f1 = std::min<int64_t>(
        std::upper_bound(faces.cumulative_area.begin(), faces.cumulative_area.end(), u_face) -
            faces.cumulative_area.begin(),
        nf - 1);
    if (r1 + r2 > 1.0) {
      r1 = 1.0 - r1;
      r2 = 1.0 - r2;
    }
    const Vec3 n1 = faces.normal[f1];
    if (n1.isZero()) continue;
    const Vec3 p1 = faces.a[f1] + r1 * faces.e1[f1] + r2 * faces.e2[f1];
    const Vec3 dir = -n1;
    IntersectLine(faces, p1, dir, f1, &hits);

    // p1 must be on the outer surface: the shells containing a point just
    // outside it (counted along the outward ray) must be none.
    int outside_depth = 0;
    for (const Hit& h : hits) {
      if (h.t < -kRayEpsilon) outside_depth += h.exit ? -1 : 1;  // reversed ray
    }
    if (outside_depth > 0) continue;
    // Walk inwards until the ray leaves the solid.
    std::sort(hits.begin(), hits.end(), [](const Hit& a, const Hit& b) { return a.t < b.t; });
    int depth = 1;
    const Hit* leave = nullptr;
    for (const Hit& h : hits) {
      if (h.t <= kRayEpsilon) continue;
      depth += h.exit ? -1 : 1;
      if (depth == 0) {
        leave = &h;
        break;
      }
    }
    if (leave == nullptr) continue;  // open surface: no far side
    const Vec3 p2 = p1 + leave->t * dir;
    const Vec3 n2 = faces.normal[leave->face];
    const Vec3 axis = p2 - p1;
    const double width = axis.norm();
    if (!(width > options.min_width && width < max_width)) continue;
    const Vec3 a = axis / width;
    // Antipodal: finger 1 pushes along +a against n1, finger 2 along -a
    // against n2; each push must lie within its contact's friction cone.
    if (-n1.dot(a) < cos_cone || n2.dot(a) < cos_cone) continue;

    const Vec3 helper = std::abs(a.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY();
    const Vec3 e1 = a.cross(helper).normalized();
    const Vec3 e2 = a.cross(e1);
    const Vec3 center = 0.5 * (p1 + p2);
    int kept = 0;
    for (int k = 0; k < options.approach_angles && kept < options.approaches_per_contact &&
                    static_cast<int>(grasps.size()) < options.num_grasps;
         ++k) {
      const double angle = angle0 + 2.0 * M_PI * k / options.approach_angles;
      const Vec3 approach = std::cos(angle) * e1 + std::sin(angle) * e2;
      for (double standoff : standoffs) {
        const Pose X_OH = GraspPose(center - standoff * approach, a, approach);
        if (object_scene.Collides(*gripper.collision(), X_OH)) continue;
        grasps.push_back({X_OH, width, standoff, p1, p2});
        ++kept;
        break;
      }
    }
  }
  return grasps;
}

absl::StatusOr<std::vector<Grasp>> SampleAntipodalGrasps(const TriangleMesh& mesh_O,
                                                         const AntipodalSamplerOptions& options,
                                                         uint64_t seed) {
  SCN_ASSIGN_OR_RETURN(const Gripper gripper, Gripper::Create());
  return SampleAntipodalGrasps(mesh_O, gripper, options, seed);
}

}  // namespace scn::planning
