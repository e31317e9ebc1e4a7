#include "core/planning/gripper.h"

#include <algorithm>
#include <array>
#include <cmath>

#include "absl/strings/str_format.h"
#include "core/common/random.h"
#include "core/geometry/pose.h"
#include "core/robot/kinematics.h"

namespace scn::planning {
namespace {

// A point on the triangulated surface of a primitive lies up to the chord
// sagitta (under 0.5 mm for the built-in capsules) inside it; deeper points
// are buried inside another primitive.
constexpr double kBuriedTolerance = 1e-3;
constexpr int kMaxRejectionRounds = 64;

// Hand-relative poses of the hand's children from forward kinematics at the
// zero configuration (any configuration gives the same relative poses).
std::array<Pose, panda::kNumFrames> ZeroConfigurationFrames(double opening) {
  return panda::ForwardKinematics(panda::JointVector::Zero(), opening);
}

Pose HandRelative(const std::array<Pose, panda::kNumFrames>& X_BF, panda::Frame frame) {
  const Pose& X_BH = X_BF[static_cast<int>(panda::Frame::kHand)];
  return X_BH.inverse() * X_BF[static_cast<int>(frame)];
}

void AppendMesh(const TriangleMesh& part, TriangleMesh* mesh) {
  const int64_t nv = mesh->vertices.rows(), nf = mesh->faces.rows();
  mesh->vertices.conservativeResize(nv + part.vertices.rows(), 3);
  mesh->vertices.bottomRows(part.vertices.rows()) = part.vertices;
  mesh->faces.conservativeResize(nf + part.faces.rows(), 3);
  mesh->faces.bottomRows(part.faces.rows()) = part.faces.array() + static_cast<int32_t>(nv);
}

// Winding number of p about a closed mesh (~1 inside, ~0 outside).
double Winding(const TriangleMesh& mesh, const Vec3& p) {
  double total = 0;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    total += TriangleSolidAngle(mesh.vertices.row(mesh.faces(f, 0)).transpose() - p,
                                mesh.vertices.row(mesh.faces(f, 1)).transpose() - p,
                                mesh.vertices.row(mesh.faces(f, 2)).transpose() - p);
  }
  return total / (4.0 * M_PI);
}

}  // namespace

Pose Gripper::X_HT() { return HandRelative(ZeroConfigurationFrames(0.0), panda::Frame::kTcp); }

absl::StatusOr<Gripper> Gripper::Create(const panda::LinkCollisionModel& model, double opening) {
  if (!(opening >= 0.0 && opening <= panda::kMaxOpening)) {
    return absl::InvalidArgumentError(absl::StrFormat(
        "Gripper::Create: opening %g m is outside [0, %g] m", opening, panda::kMaxOpening));
  }
  const std::array<Pose, panda::kNumFrames> X_BF = ZeroConfigurationFrames(opening);
  Gripper g;
  g.opening_ = opening;
  g.X_HL_ = HandRelative(X_BF, panda::Frame::kLeftFinger);
  g.X_HR_ = HandRelative(X_BF, panda::Frame::kRightFinger);
  const std::pair<panda::Link, Pose> parts[] = {{panda::Link::kHand, Pose::Identity()},
                                                {panda::Link::kLeftFinger, g.X_HL_},
                                                {panda::Link::kRightFinger, g.X_HR_}};
  g.mesh_H_.vertices.resize(0, 3);
  g.mesh_H_.faces.resize(0, 3);
  for (const auto& [link, X_HP] : parts) {
    const panda::LinkShape& shape = model.shape(link);
    if (shape.mesh_L.empty()) {
      return absl::InvalidArgumentError(
          absl::StrFormat("Gripper::Create: the %s mesh is empty", panda::LinkName(link)));
    }
    AppendMesh(TransformMesh(X_HP, shape.mesh_L), &g.mesh_H_);
    g.parts_.push_back({shape, X_HP});
  }
  g.collision_ = CollisionMesh::Create(g.mesh_H_);
  return g;
}

PointCloud SampleGripperCloud(const Gripper& gripper, int n, uint64_t seed, double pad_m) {
  PointCloud out(std::max(n, 0), 3);
  if (n <= 0) return out;
  const TriangleMesh& mesh = gripper.mesh_H_;
  // Face ranges of the parts, in the order Create appended them.
  std::vector<int64_t> part_end;
  int64_t end = 0;
  for (const auto& part : gripper.parts_) part_end.push_back(end += part.shape.mesh_L.num_faces());
  std::vector<double> cumulative(mesh.num_faces());
  double total = 0;
  for (int64_t f = 0; f < mesh.num_faces(); ++f) {
    const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
    const Vec3 b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
    const Vec3 c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
    total += 0.5 * (b - a).cross(c - a).norm();
    cumulative[f] = total;
  }
  std::vector<Pose> X_PH;
  for (const auto& part : gripper.parts_) X_PH.push_back(part.X_HP.inverse());

  // True when p_H lies inside the gripper's solid: deeper than `depth` in a
  // primitive part, or inside a mesh part other than `own` (p_H on a face
  // of part `own` counts as on its surface; own = parts_.size(): none).
  auto inside = [&](const Vec3& p_H, double depth, size_t own) {
    for (size_t k = 0; k < gripper.parts_.size(); ++k) {
      const panda::LinkShape& shape = gripper.parts_[k].shape;
      const Vec3 p_P = X_PH[k] * p_H;
      if (shape.has_primitives()) {
        if (shape.PrimitiveSignedDistance(p_P) < -depth) return true;
      } else if (k != own && Winding(shape.mesh_L, p_P) > 0.5) {
        return true;
      }
    }
    return false;
  };
  const size_t no_part = gripper.parts_.size();

  Rng rng(seed);
  int kept = 0;
  for (int round = 0; kept < n; ++round) {
    const bool filter = round < kMaxRejectionRounds;  // then accept anything
    for (int i = 0; i < n && kept < n; ++i) {
      const double u = rng.Uniform() * total;
      const int64_t f = std::min<int64_t>(
          std::upper_bound(cumulative.begin(), cumulative.end(), u) - cumulative.begin(),
          mesh.num_faces() - 1);
      double r1 = rng.Uniform(), r2 = rng.Uniform();
      if (r1 + r2 > 1.0) {
        r1 = 1.0 - r1;
        r2 = 1.0 - r2;
      }
      const Vec3 a = mesh.vertices.row(mesh.faces(f, 0)).transpose();
      const Vec3 b = mesh.vertices.row(mesh.faces(f, 1)).transpose();
      const Vec3 c = mesh.vertices.row(mesh.faces(f, 2)).transpose();
      const Vec3 p = a + r1 * (b - a) + r2 * (c - a);
      const size_t own = std::upper_bound(part_end.begin(), part_end.end(), f) - part_end.begin();
      // Buried by more than the triangulation tolerance: not outer surface.
      if (filter && inside(p, kBuriedTolerance, own)) continue;
      Vec3 q = p;
      if (pad_m > 0) {
        // The winding of a part's shells is not trusted to be outward: of
        // the two normal directions, the one whose point 1 mm away is not
        // inside the gripper.
        Vec3 normal = (b - a).cross(c - a);
        if (normal.norm() > 0) {
          normal.normalize();
          if (inside(p + 1e-3 * normal, 0, no_part) && !inside(p - 1e-3 * normal, 0, no_part)) {
            normal = -normal;
          }
          q = p + pad_m * normal;
        }
        // At a seam a face may look onto another part: that point of the
        // grown surface is the other part's to give.
        if (filter && inside(q, 0, no_part)) continue;
      }
      out.row(kept++) = q.cast<float>().transpose();
    }
  }
  return out;
}

bool AboveTable(const PointCloud& cloud_H, const Pose& X_BH, double z_min) {
  const Mat3 R = X_BH.linear();
  const Vec3 t = X_BH.translation();
  for (Eigen::Index i = 0; i < cloud_H.rows(); ++i) {
    const double z = R.row(2).dot(cloud_H.row(i).cast<double>()) + t.z();
    if (z < z_min) return false;
  }
  return true;
}

}  // namespace scn::planning
