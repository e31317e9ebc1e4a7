#include "core/perception/mirror_completion.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <unordered_map>
#include <vector>

#include "core/common/status.h"
#include "core/geometry/voxel_key.h"

namespace scn::perception {
namespace {

// The measured depth (m) at the pixel nearest the point p_C in the camera
// frame C; 0 for no return or outside the image.
double DepthAt(const DepthFrame& f, const Vec3& p_C) {
  const int64_t pixel = NearestPixel(f.intrinsics, p_C, 1e-6);
  return pixel < 0 ? 0.0 : PixelDepth_m(f, size_t(pixel));
}

// The seen points by cell of min_gap: a reflected point within min_gap of
// one of them lies in one of the 27 cells about its own.
class SeenPoints {
 public:
  SeenPoints(const PointCloud& points_B, double gap) : gap_(gap) {
    for (Eigen::Index i = 0; i < points_B.rows(); ++i) {
      const Vec3 p = points_B.row(i).cast<double>().transpose();
      cells_[VoxelKeyOf(p, gap)].push_back(p);
    }
  }
  bool Near(const Vec3& p) const {
    const int64_t x = static_cast<int64_t>(std::floor(p.x() / gap_));
    const int64_t y = static_cast<int64_t>(std::floor(p.y() / gap_));
    const int64_t z = static_cast<int64_t>(std::floor(p.z() / gap_));
    for (int64_t dx = -1; dx <= 1; ++dx)
      for (int64_t dy = -1; dy <= 1; ++dy)
        for (int64_t dz = -1; dz <= 1; ++dz) {
          auto it = cells_.find(VoxelKey(x + dx, y + dy, z + dz));
          if (it == cells_.end()) continue;
          for (const Vec3& q : it->second)
            if ((q - p).squaredNorm() < gap_ * gap_) return true;
        }
    return false;
  }

 private:
  double gap_;
  std::unordered_map<int64_t, std::vector<Vec3>> cells_;
};

}  // namespace

absl::StatusOr<MirroredSurface> TurnAboutVertical(const PointCloud& points_B,
                                                  const PointCloud& normals_B, const Plane& table_B,
                                                  const DepthFrame& frame,
                                                  const MirrorCompletionOptions& o) {
  if (!(o.step_m > 0) || !(o.max_shift_m >= 0) || !(o.max_back_m >= 0) || !(o.seen_margin_m >= 0) ||
      !(o.max_seen_share >= 0 && o.max_seen_share <= 1) || !(o.min_gap_m > 0) ||
      !(o.fill_gap_m > 0) || !std::isfinite(o.max_shift_m) || !std::isfinite(o.max_back_m) ||
      !std::isfinite(o.seen_margin_m) || !std::isfinite(o.min_gap_m) ||
      !std::isfinite(o.fill_gap_m) || (o.max_shift_m + o.max_back_m) / o.step_m > 10000) {
    return absl::InvalidArgumentError(
        "TurnAboutVertical: step_m > 0, (max_back_m + max_shift_m) / step_m <= 10000, "
        "seen_margin_m >= 0, max_seen_share in [0, 1], min_gap_m and fill_gap_m > 0 (all "
        "finite)");
  }
  if (!table_B.normal_B.allFinite() || std::abs(table_B.normal_B.norm() - 1) > 1e-6 ||
      !std::isfinite(table_B.offset_m)) {
    return absl::InvalidArgumentError("TurnAboutVertical: the table normal must be a unit vector");
  }
  if (normals_B.rows() != points_B.rows())
    return absl::InvalidArgumentError("TurnAboutVertical: one normal per point");
  if (!points_B.allFinite() || !normals_B.allFinite())
    return absl::InvalidArgumentError("TurnAboutVertical: non-finite point or normal");
  if (absl::Status st = ValidateFrame(frame); !st.ok()) return st;
  MirroredSurface out;
  out.points_B.resize(0, 3);
  out.normals_B.resize(0, 3);
  const Eigen::Index n = points_B.rows();
  if (n < 3) return out;

  // The table frame of the view: up the table's normal, d the camera's
  // horizontal direction toward the object, e across it.
  const Vec3 up = table_B.normal_B;
  Vec3 centroid = Vec3::Zero();
  for (Eigen::Index i = 0; i < n; ++i) centroid += points_B.row(i).cast<double>().transpose();
  centroid /= static_cast<double>(n);
  Vec3 d = centroid - frame.X_BC.translation();
  d -= d.dot(up) * up;
  if (d.norm() < 1e-6) {
    // A camera straight above: any horizontal direction serves; the image
    // bounds the centre in every one alike.
    d = (std::abs(up.x()) < 0.9 ? Vec3::UnitX() : Vec3::UnitY()).cross(up);
  }
  d.normalize();
  const Vec3 e = up.cross(d);
  double a_min = std::numeric_limits<double>::infinity(), a_max = -a_min;
  double b_min = a_min, b_max = -a_min, height = 0;
  for (Eigen::Index i = 0; i < n; ++i) {
    const Vec3 p = points_B.row(i).cast<double>().transpose();
    a_min = std::min(a_min, d.dot(p));
    a_max = std::max(a_max, d.dot(p));
    b_min = std::min(b_min, e.dot(p));
    b_max = std::max(b_max, e.dot(p));
    height = std::max(height, table_B.SignedDistance(p));
  }
  // The point of the table under the origin is -offset * up.
  const Vec3 base = 0.5 * (b_min + b_max) * e + (0.5 * height - table_B.offset_m) * up;
  const double a0 = 0.5 * (a_min + a_max);

  const SeenPoints seen(points_B, o.min_gap_m);
  std::vector<uint8_t> kept(n);  // reflections not on the seen surface, per centre
  const Pose X_CB = frame.X_BC.inverse();
  // The half turn about the vertical through c: the horizontal offset from
  // c changes sign, the height stays.
  auto half_turn = [&](const Vec3& v) { return Vec3(v - 2 * (v.dot(d) * d + v.dot(e) * e)); };
  auto reflect = [&](Eigen::Index i, const Vec3& c) {
    return Vec3(c + half_turn(points_B.row(i).cast<double>().transpose() - c));
  };
  auto try_centre = [&](const Vec3& c, std::vector<uint8_t>* keep, double* share) {
    int64_t tested = 0, contradicted = 0;
    for (Eigen::Index i = 0; i < n; ++i) {
      const Vec3 q = reflect(i, c);
      (*keep)[i] = seen.Near(q) ? 0 : 1;
      if (!(*keep)[i]) continue;
      const Vec3 q_C = X_CB * q;
      const double measured = DepthAt(frame, q_C);
      if (!(measured > 0)) continue;  // no return there, or outside the image: no evidence
      ++tested;
      if (q_C.z() < measured - o.seen_margin_m) ++contradicted;
    }
    *share = tested > 0 ? static_cast<double>(contradicted) / static_cast<double>(tested) : 0.0;
    return *share <= o.max_seen_share;
  };
  // The first run of passing positions, from the nearest; its farthest.
  const int back = static_cast<int>(std::floor(o.max_back_m / o.step_m + 1e-9));
  const int ahead = static_cast<int>(std::floor(o.max_shift_m / o.step_m + 1e-9));
  std::vector<uint8_t> trial(n);
  for (int k = -back; k <= ahead; ++k) {
    const double shift = k * o.step_m;
    const Vec3 c = base + (a0 + shift) * d;
    double share = 0;
    ++out.positions_tried;
    if (!try_centre(c, &trial, &share)) {
      if (out.found) break;
      continue;
    }
    out.found = true;
    out.centre_B = c;
    out.shift_m = shift;
    out.seen_share = share;
    kept.swap(trial);
  }
  if (!out.found) return out;
  Eigen::Index m = 0;
  for (Eigen::Index i = 0; i < n; ++i) m += kept[i];
  out.points_B.resize(m, 3);
  out.normals_B.resize(m, 3);
  for (Eigen::Index i = 0, j = 0; i < n; ++i) {
    if (!kept[i]) continue;
    out.points_B.row(j) = reflect(i, out.centre_B).cast<float>().transpose();
    const Vec3 nrm = half_turn(normals_B.row(i).cast<double>().transpose());
    out.normals_B.row(j) =
        (nrm.norm() > 0 ? Vec3(nrm.normalized()) : nrm).cast<float>().transpose();
    ++j;
  }
  return out;
}

absl::StatusOr<HalfTurnSurface> CompleteByHalfTurn(const PointCloud& points_B,
                                                   const PointCloud& normals_B,
                                                   const Plane& table_B, const DepthFrame& frame,
                                                   const MirrorCompletionOptions& o,
                                                   const ShapeCompletionOptions& hull) {
  HalfTurnSurface out;
  SCN_ASSIGN_OR_RETURN(out.turn, TurnAboutVertical(points_B, normals_B, table_B, frame, o));
  out.found = out.turn.found;
  out.points_B.resize(0, 3);
  out.normals_B.resize(0, 3);
  if (!out.found) return out;
  PointCloud both(points_B.rows() + out.turn.points_B.rows(), 3);
  both << points_B, out.turn.points_B;
  ShapeCompletionOptions under = hull;
  under.walls = under.walls && o.fill_walls;
  SCN_ASSIGN_OR_RETURN(CompletedSurface walls, CompleteOnTable(both, table_B, under));
  const SeenPoints covered(both, o.fill_gap_m);
  std::vector<Eigen::Index> fill;
  for (Eigen::Index i = 0; i < walls.points_B.rows(); ++i)
    if (!covered.Near(walls.points_B.row(i).cast<double>().transpose())) fill.push_back(i);
  out.turned = out.turn.points_B.rows();
  const Eigen::Index m = out.turned + static_cast<Eigen::Index>(fill.size());
  out.points_B.resize(m, 3);
  out.normals_B.resize(m, 3);
  out.points_B.topRows(out.turned) = out.turn.points_B;
  out.normals_B.topRows(out.turned) = out.turn.normals_B;
  for (size_t j = 0; j < fill.size(); ++j) {
    out.points_B.row(out.turned + j) = walls.points_B.row(fill[j]);
    out.normals_B.row(out.turned + j) = walls.normals_B.row(fill[j]);
  }
  out.turn.points_B.resize(0, 3);
  out.turn.normals_B.resize(0, 3);
  return out;
}

}  // namespace scn::perception
